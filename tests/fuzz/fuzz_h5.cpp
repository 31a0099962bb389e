// libFuzzer harness: the reading path of `mrac report`, `verify` and `inspect` on hostile output
// files. Structure-aware: HDF5 itself is not robust to arbitrary bytes (its own parser is not what
// we test), so the input is a recipe of mutations applied with the HDF5 library to a valid output
// (h5_mutate.hpp writeSeed: 4 steps on ASIMO, with or without a PD verification and a closed loop). The mutated
// file then goes through formats::readClipOutput, tool::rebuildReport (the recorded parameters and
// report JSON, assessFeasibility), the report JSON, the HTML page and the .h5 rewrite of verify.
// std::runtime_error (a refusal naming the file) is the expected answer to a bad file; anything else,
// a sanitizer report or a broken invariant of what the reader accepted is a finding.
//
// Recipe: a header byte (bit 0: the seed with verify/, PD and closed loop, else the plain run
// output; bit 1: also the .h5 rewrite of verify, writeHdf5 of what was read, the costly part), then
// up to 16 operations, each an opcode byte and its operands (bytes past the end read as 0):
//   0 replace a dataset: dataset, rank, rows, cols, one value for all (value 255: declared only, no
//     storage; over 4096 values, rank 1 or 2, at most 2^28 values and 2^20 columns: chunked and deflated,
//     every chunk the same compressed bytes, so 2·10⁸ rows of a constant fit ~1.5 MB; else declared only)
//   1 set one value: dataset, row (u16), col (u8), value
//   2 set a number attribute: object, attribute name, value, type (f64 f32 i32 u8 i64), count (1, 0, 2, 4)
//   3 set a string attribute: object, attribute name, text (u8 length + bytes), fixed length or not
//   4 delete: an attribute (object, name) or a link (dataset or group)
//   5 JSON: set a field of the recorded report or parameters (a JSON pointer from a list) to a value
//     from a list, or delete it
//   6 joint_names: n strings, or a numeric dataset
// Every operation starts with a dataset operand (used by 0, 1, 6 only; the others read theirs after).
// dataset/object operands are a byte indexing the seed's lists (modulo their size) or 255 and a name
// (u8 length + bytes); attribute names and JSON pointers a byte indexing the lists below; values a
// byte: < 32 an interesting double, < 128 the integer byte - 48, else the next 8 bytes raw.
#include <unistd.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clip_file.hpp"
#include "h5_mutate.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Bytes {
  const uint8_t* p;
  size_t n, i = 0;
  bool more() const { return i < n; }
  uint8_t u8() { return i < n ? p[i++] : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  double f64() {
    uint64_t b = 0;
    for (int k = 0; k < 8; ++k) b |= static_cast<uint64_t>(u8()) << (8 * k);
    double x;
    std::memcpy(&x, &b, sizeof x);
    return x;
  }
  double value() {
    static const double kValues[32] = {0,
                                       1,
                                       -1,
                                       2,
                                       0.5,
                                       16,
                                       17,
                                       1000,
                                       -5,
                                       NAN,
                                       INFINITY,
                                       -INFINITY,
                                       1e300,
                                       -1e300,
                                       1e-300,
                                       2147483648.0,
                                       4294967296.0,
                                       4294967297.0,
                                       9007199254740992.0,
                                       9.2233720368547758e18,
                                       DBL_MAX,
                                       DBL_MIN,
                                       -0.0,
                                       100,
                                       200,
                                       1e5,
                                       100001,
                                       7,
                                       3,
                                       6,
                                       0.01,
                                       1e9};
    const uint8_t k = u8();
    if (k < 32) return kValues[k];
    if (k < 128) return static_cast<double>(k) - 48;
    return f64();
  }
  std::string text() {
    const size_t len = u8();
    std::string s;
    for (size_t k = 0; k < len && more(); ++k) s.push_back(static_cast<char>(u8()));
    return s;
  }
};

struct Variant {
  std::string bytes;  // the valid output
  std::vector<std::string> datasets;  // every dataset of it
  std::vector<std::vector<hsize_t>> dims;
  std::vector<std::string> objects;  // groups and datasets, "/" first (attribute owners)
  std::string report, parameters;  // the recorded JSON
};
struct Seed {
  mrac::Robot robot;
  Variant plain, verified;
  std::string dir;  // this process's work folder
};

herr_t visit(hid_t, const char* name, const H5O_info_t* info, void* op) {
  Variant& s = *static_cast<Variant*>(op);
  if (std::string(name) == ".") return 0;
  s.objects.push_back(name);
  if (info->type == H5O_TYPE_DATASET) s.datasets.push_back(name);
  return 0;
}

const Seed& seed() {
  static const Seed s = [] {
    Seed x;
    // HDF5 recycles its own freed blocks without limit: each file open callocs ~1 MB of cache
    // structures, which under ASan is an mmap, page faults and an munmap per execution otherwise.
    H5set_free_list_limits(-1, -1, -1, -1, -1, -1);
    x.robot = mrac::formats::loadRobot(MRAC_MODELS_DIR "/asimo");
    const char* shm = "/dev/shm";
    x.dir = (fs::path(fs::is_directory(shm) ? shm : fs::temp_directory_path().c_str()) /
             ("mrac_fuzz_h5_" + std::to_string(::getpid())))
                .string();
    fs::create_directories(x.dir);
    static std::string dir;  // removed when the fuzzer or the replay exits
    dir = x.dir;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(dir, ec);
    });
    for (const bool verified : {false, true}) {
      Variant& v = verified ? x.verified : x.plain;
      const std::string path = x.dir + (verified ? "/seed_verified.h5" : "/seed.h5");
      mrac::h5test::writeSeed(path, x.robot, MRAC_MODELS_DIR "/asimo", 4, verified);
      std::ifstream in(path, std::ios::binary);
      v.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      const hid_t f = mrac::h5test::openForWriting(path);
      v.objects.push_back("/");
      H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, visit, &v, H5O_INFO_BASIC);
      for (const std::string& d : v.datasets) {
        std::vector<hsize_t> dd;
        mrac::h5test::readDataset(f, d, &dd);
        v.dims.push_back(dd);
      }
      v.report = mrac::h5test::stringAttr(f, "/", "report");
      v.parameters = mrac::h5test::stringAttr(f, "/", "parameters");
      H5Fclose(f);
    }
    return x;
  }();
  return s;
}

const char* kAttributes[] = {"rate",
                             "lead_in",
                             "format",
                             "report",
                             "parameters",
                             "robot_config",
                             "clip",
                             "verdict",
                             "reasons",
                             "cop_agreement_median",
                             "cop_agreement_p95",
                             "simulator",
                             "control_rate",
                             "substeps",
                             "support_margin",
                             "modification",
                             "distribution",
                             "filter_lost",
                             "lost_time",
                             "lost_reason",
                             "reference_cop_agreement_median",
                             "note",
                             "units",
                             "columns",
                             "mrac_version"};
const char* kPointers[] = {"/ik",
                           "/ik/hand_error_median_m",
                           "/ik/hand_error_median_m/0",
                           "/ik/hand_error_p95_m/1",
                           "/ik/min_self_collision_distance_m",
                           "/ik/collision_margin_m",
                           "/ik/not_converged_steps",
                           "/ik/torso_limited_steps",
                           "/ik/legs_unreachable_steps",
                           "/lost",
                           "/lost/lost",
                           "/lost/at_s",
                           "/lost/reason",
                           "/lost/reference_duration_s",
                           "/reference",
                           "/reference/time_outside_s",
                           "/reference/max_excursion_m",
                           "/tasks",
                           "/tasks/mode",
                           "/tasks/actor_turn_rad",
                           "/reasons",
                           "/reasons/0",
                           "/input",
                           "/verify",
                           "/closed_loop",
                           "/timing_s",
                           "/verdict",
                           "/friction",
                           "/margin",
                           "/speed",
                           "/rate",
                           "/modification",
                           "/distribution",
                           ""};
const json kJsonValues[] = {json::array(),
                            json::object(),
                            nullptr,
                            true,
                            "x",
                            1e300,
                            -1,
                            0,
                            1.5,
                            json::array({1}),
                            json::array({1, 2}),
                            json::array({nullptr, nullptr}),
                            "converted as a whole-body clip",
                            json::array({"a", 1}),
                            2147483648.0,
                            -1e300};

template <typename T, size_t N>
const T& pick(const T (&a)[N], uint8_t k) {
  return a[k % N];
}

hsize_t dimension(Bytes& in, hsize_t orig) {
  const uint8_t k = in.u8();
  switch (k) {
    case 0: return orig;
    case 1: return orig ? orig - 1 : 0;
    case 2: return orig + 1;
    case 3: return 0;
    case 4: return 1;
    case 5: return hsize_t(1) << 31;
    case 6: return (hsize_t(1) << 32) + 1;
    case 7: return 200000000;
    case 8: return hsize_t(1) << 62;
    default: return k - 9;
  }
}

// A dataset or object: a byte indexing `list`, or 255 and its name (u8 length + bytes: the
// regression inputs name what they mutate, so they keep their meaning when the format grows).
std::string name(Bytes& in, const std::vector<std::string>& list) {
  const uint8_t k = in.u8();
  return k == 255 ? in.text() : list[k % list.size()];
}

void apply(hid_t f, Bytes& in, const Variant& s) {
  using namespace mrac::h5test;
  for (int op = 0; op < 16 && in.more(); ++op) {
    const uint8_t code = in.u8() % 7;
    const std::string ds = name(in, s.datasets);
    switch (code) {
      case 0: {
        std::vector<hsize_t> d0 = {4};
        for (size_t k = 0; k < s.datasets.size(); ++k)
          if (s.datasets[k] == ds) d0 = s.dims[k];
        const int rank = 1 + in.u8() % 3;
        std::vector<hsize_t> dims;
        dims.push_back(dimension(in, d0.empty() ? 4 : d0[0]));
        if (rank >= 2) dims.push_back(dimension(in, d0.size() > 1 ? d0[1] : 1));
        if (rank >= 3) dims.push_back(1 + in.u8() % 3);
        const uint8_t vk = in.u8();
        double total = 1;
        for (hsize_t x : dims) total *= static_cast<double>(x);
        std::vector<double> values;
        if (vk != 255) {
          Bytes v{&vk, 1};
          values = {v.value()};
        }
        // Deflated only while a chunk (one row of cols values at least) stays small: a row of 2·10⁸
        // columns would be a 1.6 GB chunk buffer here, the harness's memory and not the reader's.
        const bool narrow = dims.size() == 1 || dims[1] <= (hsize_t(1) << 20);
        if (!values.empty() && total > 4096 && dims.size() <= 2 && total <= double(1 << 28) && narrow)
          replaceDatasetDeflated(f, ds, dims, values[0]);  // large and compressible: a small file
        else
          replaceDataset(f, ds, dims, total <= 4096 ? values : std::vector<double>{});
        break;
      }
      case 1: {
        const hsize_t row = in.u16() % 8, col = in.u8();
        setValue(f, ds, row, col, in.value());
        break;
      }
      case 2: {
        const std::string obj = name(in, s.objects);
        const char* name = pick(kAttributes, in.u8());
        const double x = in.value();
        const hid_t types[5] = {H5T_IEEE_F64LE, H5T_IEEE_F32LE, H5T_STD_I32LE, H5T_STD_U8LE, H5T_STD_I64LE};
        const hid_t type = types[in.u8() % 5];
        const hsize_t counts[4] = {1, 0, 2, 4};
        const hsize_t n = counts[in.u8() % 4];
        // HDF5 refuses a zero-sized simple dataspace for attributes; counts 0 become "absent".
        if (n == 0)
          deleteAttr(f, obj, name);
        else
          setNumberAttr(f, obj, name, std::isfinite(x) || type == H5T_IEEE_F64LE || type == H5T_IEEE_F32LE ? x : 0,
                        type, n);
        break;
      }
      case 3: {
        const std::string obj = name(in, s.objects);
        const char* name = pick(kAttributes, in.u8());
        const std::string text = in.text();
        setStringAttr(f, obj, name, text, in.u8() & 1);
        break;
      }
      case 4: {
        if (in.u8() & 1) {
          const std::string obj = name(in, s.objects);
          deleteAttr(f, obj, pick(kAttributes, in.u8()));
        } else {
          deleteLink(f, name(in, s.objects));
        }
        break;
      }
      case 5: {
        const bool report = in.u8() & 1;
        const std::string attr = report ? "report" : "parameters";
        std::string current = stringAttr(f, "/", attr);
        json j = json::parse(current.empty() ? (report ? s.report : s.parameters) : current, nullptr, false);
        if (j.is_discarded() || !j.is_object()) j = json::object();
        const std::string pointer = pick(kPointers, in.u8());
        const uint8_t vk = in.u8();
        try {
          const json::json_pointer p(pointer);
          if (vk == 255 && !pointer.empty()) {
            json& parent = j[p.parent_pointer()];
            if (parent.is_object()) parent.erase(p.back());
          } else if (vk == 254) {
            j[p] = in.value();  // a number, maybe NaN: dumped as null
          } else {
            j[p] = pick(kJsonValues, vk);
          }
        } catch (const json::exception&) {  // the pointer through a non-container: leave as is
        }
        setStringAttr(f, "/", attr, j.dump(-1, ' ', false, json::error_handler_t::replace));
        break;
      }
      case 6: {
        const uint8_t n = in.u8();
        deleteLink(f, "joint_names");
        if (n & 0x80) {
          replaceDataset(f, "joint_names", {hsize_t(n & 0x3f)}, {1.0});
        } else {
          const hid_t t = H5Tcopy(H5T_C_S1);
          H5Tset_size(t, H5T_VARIABLE);
          const hsize_t count = n;
          const hid_t sp = H5Screate_simple(1, &count, nullptr);
          const hid_t d = H5Dcreate2(f, "joint_names", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
          std::vector<const char*> names(count, "j");
          if (d >= 0 && count) H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, names.data());
          if (d >= 0) H5Dclose(d);
          H5Sclose(sp);
          H5Tclose(t);
        }
        break;
      }
    }
  }
}

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_h5: broken invariant: %s\n", what);
  std::abort();
}

// What the reader promises of a file it accepted (hdf5_reader.hpp, docs/robustness.md).
void checkAccepted(const mrac::formats::ClipFile& c) {
  const mrac::ClipResult& r = c.result;
  const int T = r.steps();
  if (!(r.rate > 0 && std::isfinite(r.rate))) broken("rate");
  for (int i = 1; i < T; ++i)
    if (!(r.time(i, 0) > r.time(i - 1, 0))) broken("time increasing");
  if (r.q.cols < 7 || r.v.cols != r.q.cols - 1) broken("nq, nv");
  if (static_cast<int>(r.joint_names.size()) != r.q.cols - 7) broken("joint_names");
  for (const mrac::Table* t : {&r.q,
                               &r.v,
                               &r.a,
                               &r.tau,
                               &r.com,
                               &r.zmp_reference,
                               &r.zmp_commanded,
                               &r.zmp_output,
                               &r.reference_supported,
                               &r.reference_distance,
                               &r.output_distance,
                               &r.f_net,
                               &r.support_count,
                               &r.support_shrunk_count,
                               &r.torso_desired,
                               &r.torso_modified,
                               &r.delta,
                               &r.mode,
                               &r.flight,
                               &r.distribution_status,
                               &r.modification_iterations,
                               &r.residual_paper,
                               &r.residual_exact,
                               &r.f_t_norm})
    if (t->rows() != T || t->data.size() != static_cast<size_t>(T) * t->cols)
      broken("a table of another length than time");
  for (int k = 0; k < 2; ++k)
    for (const mrac::Table* t :
         {&r.foot_force[k], &r.foot_moment_z[k], &r.foot_zmp[k], &r.ankle_moment[k], &r.foot_eta[k]})
      if (t->rows() != T) broken("a foot table of another length than time");
  for (const mrac::RunTable* t : {&r.support, &r.support_shrunk})
    if (t->rows() != T || t->cols != 2 * mrac::kMaxSupportVertices)
      broken("a polygon table of another length than time");
  for (int i = 0; i < T; ++i) {
    const double n = r.support_count(i, 0), m = r.support_shrunk_count(i, 0);
    if (!(n >= 0 && n <= mrac::kMaxSupportVertices && m >= 0 && m <= mrac::kMaxSupportVertices))
      broken("polygon counts");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const Seed& s = seed();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Bytes in{data, size};
  const uint8_t header = in.u8();
  const Variant& variant = header & 1 ? s.verified : s.plain;
  const std::string path = s.dir + "/case.h5";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(variant.bytes.data(), static_cast<std::streamsize>(variant.bytes.size()));
  }
  const hid_t f = mrac::h5test::openForWriting(path);
  if (f < 0) std::abort();
  apply(f, in, variant);
  if (H5Fclose(f) < 0) std::abort();

  mrac::tool::ReopenedClip c;
  c.path = path;
  static const bool verbose = std::getenv("MRAC_FUZZ_VERBOSE") != nullptr;  // prints the refusals
  try {
    c.file = mrac::formats::readClipOutput(path);
  } catch (const std::runtime_error& e) {
    if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
    return 0;
  }
  checkAccepted(c.file);
  c.robot_arg = MRAC_MODELS_DIR "/asimo";
  c.robot = s.robot;
  try {
    mrac::tool::rebuildReport(c);
  } catch (const std::runtime_error& e) {
    if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
    return 0;
  }
  if (verbose) std::fprintf(stderr, "accepted: %s\n", verdictName(c.report.feasibility.verdict));
  // What report and verify write from it (rewriteOutputs, without the files but the .h5).
  const std::string report_text = mrac::formats::reportJson(c.report);
  const mrac::verify::Verification* v = c.file.verification ? &*c.file.verification : nullptr;
  const mrac::verify::ClosedLoopResult* cl = c.file.closed_loop ? &*c.file.closed_loop : nullptr;
  (void)mrac::formats::htmlReport(c.robot, c.file.result, c.report.feasibility, "case.bvh", v, cl, {});
  if (!(header & 2)) return 0;
  mrac::formats::OutputMetadata meta;
  meta.parameters_json = c.attr("parameters");
  meta.report_json = report_text;
  mrac::formats::writeHdf5(s.dir + "/rewritten.h5", c.robot, c.file.result, meta, v, cl);
  return 0;
}
