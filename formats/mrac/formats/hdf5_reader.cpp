#include "mrac/formats/hdf5_reader.hpp"

#include "mrac/formats/hdf5_quiet.hpp"
#include "mrac/formats/regular_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace mrac::formats {

namespace {

// Bounds of what an mrac output can hold, checked before anything is allocated (docs/robustness.md).
constexpr hsize_t kMaxColumns = 1 << 16;  // q of a robot with 65,536 DoF: far beyond any model
// Deflate (the writer's filter) compresses at most ~1032:1: a dataset declaring more bytes than this
// many times its stored size is not data but a declared size (chunks never written, fill values).
constexpr double kMaxCompression = 1100;
constexpr double kMaxRate = 1e5;  // Hz

// A name in a message: names come from the file too, so no raw control or non-ASCII bytes.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c >= 0x20 && c < 0x7f ? c : '?';
  return out + "'";
}

// A string or numeric scalar attribute as text (floats to full precision); empty for other types.
// Non-scalar attributes are refused: reading one into a single value would write past it.
std::string attrText(hid_t a, const std::string& where, const std::string& name) {
  std::string out;
  const hid_t t = H5Aget_type(a);
  const hid_t s = H5Aget_space(a);
  const hssize_t n = s < 0 ? -1 : H5Sget_simple_extent_npoints(s);
  if (s >= 0) H5Sclose(s);
  const H5T_class_t cls = H5Tget_class(t);
  if (n != 1 && (cls == H5T_STRING || cls == H5T_FLOAT || cls == H5T_INTEGER)) {
    H5Tclose(t);
    throw std::runtime_error(where + "attribute " + quoted(name) + " holds " + std::to_string(n) +
                             " values, expected one");
  }
  if (cls == H5T_STRING && H5Tis_variable_str(t) > 0) {
    char* v = nullptr;
    const hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(t));
    if (H5Aread(a, mt, &v) >= 0 && v) {
      out = v;
      H5free_memory(v);
    }
    H5Tclose(mt);
  } else if (cls == H5T_STRING) {  // fixed length (h5py, h5repack): as written, up to the first NUL
    const size_t size = H5Tget_size(t);
    if (size > 0 && size < (1u << 26)) {  // 64 MiB: a report is kilobytes
      std::string buf(size + 1, '\0');
      const hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, size + 1);
      H5Tset_strpad(mt, H5T_STR_NULLTERM);
      H5Tset_cset(mt, H5Tget_cset(t));
      if (H5Aread(a, mt, buf.data()) >= 0) out = buf.c_str();
      H5Tclose(mt);
    }
  } else if (cls == H5T_FLOAT || cls == H5T_INTEGER) {  // integers too: a rate of 200 is as good as 200.0
    double x = 0;
    if (H5Aread(a, H5T_NATIVE_DOUBLE, &x) >= 0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", x);
      out = buf;
    }
  }
  H5Tclose(t);
  return out;
}

std::string withoutPrefix(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0 ? s.substr(prefix.size()) : s;
}

struct File {
  hid_t id = -1;
  std::string path;
  ~File() {
    if (id >= 0) H5Fclose(id);
  }
  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(path + ": " + what); }

  bool has(const std::string& name) const {
    // H5Lexists needs every parent to exist: check the path one level at a time.
    size_t pos = 0;
    while (true) {
      pos = name.find('/', pos + 1);
      const std::string part = name.substr(0, pos);
      if (H5Lexists(id, part.c_str(), H5P_DEFAULT) <= 0) return false;
      if (pos == std::string::npos) return true;
    }
  }
  std::string stringAttr(const std::string& object, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(id, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return std::string();
    std::string out;
    try {
      out = attrText(a, path + ": " + object + ": ", name);
    } catch (...) {
      H5Aclose(a);
      throw;
    }
    H5Aclose(a);
    return out;
  }
  /// A number attribute of `object` (written as a float; integers and numeric text accepted), or
  /// `fallback` when absent; anything else is refused naming the attribute.
  double numberAttr(const std::string& object, const std::string& name, double fallback) const {
    const std::string text = stringAttr(object, name);
    return text.empty() ? fallback : number(text, object + ": attribute " + quoted(name));
  }
  double number(const std::string& text, const std::string& what) const {
    const char* b = text.c_str();
    char* e = nullptr;
    errno = 0;
    const double x = std::strtod(b, &e);
    if (e == b || *e != '\0' || errno == ERANGE) fail(what + " is not a number");
    return x;
  }
  /// An open dataset, closed when it goes out of scope; a missing one is refused naming it.
  struct Dataset {
    hid_t id;
    Dataset(const File& f, const std::string& name) : id(H5Dopen2(f.id, name.c_str(), H5P_DEFAULT)) {
      if (id < 0) f.fail("dataset " + quoted(name) + " is missing (not an mrac output?)");
    }
    ~Dataset() { H5Dclose(id); }
    Dataset(const Dataset&) = delete;
    Dataset& operator=(const Dataset&) = delete;
  };
  /// The declared shape of a per-step table: rank 1 or 2, `expected_cols` columns (any number up to
  /// kMaxColumns when < 0) and `expected_rows` rows (any when < 0), numeric, and no more values declared
  /// than its stored bytes can hold; all checked before anything is allocated.
  struct Shape {
    hsize_t rows = 0;
    int cols = 1;
  };
  /// The declared rank of `d` (−1 when unreadable) and, for rank 1 or 2, its dimensions (else {0, 1}).
  static int declared(const Dataset& d, hsize_t (&dims)[2]) {
    dims[0] = 0, dims[1] = 1;
    const hid_t s = H5Dget_space(d.id);
    const int rank = s < 0 ? -1 : H5Sget_simple_extent_ndims(s);
    if (rank >= 1 && rank <= 2) H5Sget_simple_extent_dims(s, dims, nullptr);
    if (s >= 0) H5Sclose(s);
    return rank;
  }
  Shape shape(const Dataset& d, const std::string& name, int expected_cols, int expected_rows,
              const std::string& rows_of) const {
    hsize_t dims[2];
    const int rank = declared(d, dims);
    if (rank < 1 || rank > 2)
      fail("dataset " + quoted(name) + " has rank " + std::to_string(rank) + ", expected 1 or 2");
    const hid_t type = H5Dget_type(d.id);
    const H5T_class_t cls = H5Tget_class(type);
    const size_t element = H5Tget_size(type);
    H5Tclose(type);
    if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail("dataset " + quoted(name) + " is not numeric");
    if (rank == 2 && (dims[1] == 0 || dims[1] > kMaxColumns))
      fail("dataset " + quoted(name) + " has " + std::to_string(dims[1]) + " columns" +
           (expected_cols >= 0 ? ", expected " + std::to_string(expected_cols)
                               : ", expected 1 to " + std::to_string(kMaxColumns)));
    const int cols = rank == 1 ? 1 : static_cast<int>(dims[1]);
    if (expected_cols >= 0 && cols != expected_cols)
      fail("dataset " + quoted(name) + " has " + std::to_string(cols) + " columns, expected " +
           std::to_string(expected_cols));
    if (expected_rows >= 0 && dims[0] != static_cast<hsize_t>(expected_rows))
      fail("dataset " + quoted(name) + " has " + std::to_string(dims[0]) + " rows, expected " +
           std::to_string(expected_rows) + " (the length of " + quoted(rows_of) + "; truncated file?)");
    if (dims[0] > static_cast<hsize_t>(std::numeric_limits<int>::max() / cols))
      fail("dataset " + quoted(name) + " declares " + std::to_string(dims[0]) +
           " rows (more than an mrac output can hold)");
    const double declared_bytes = static_cast<double>(dims[0]) * cols * static_cast<double>(element);
    const double stored = static_cast<double>(H5Dget_storage_size(d.id));
    if (declared_bytes > 0 && declared_bytes > kMaxCompression * stored + 4096)
      fail("dataset " + quoted(name) + " declares " + std::to_string(dims[0]) + " x " + std::to_string(cols) +
           " values but the file holds only " + std::to_string(static_cast<long long>(stored)) + " bytes of them");
    return {dims[0], cols};
  }
  /// A per-step table (see shape), read whole once its shape is checked.
  Table table(const std::string& name, int expected_cols, int expected_rows,
              const std::string& rows_of = "time") const {
    const Dataset d(*this, name);
    const Shape sh = shape(d, name, expected_cols, expected_rows, rows_of);
    Table t(sh.cols);
    t.data.resize(static_cast<size_t>(sh.rows) * sh.cols);
    const herr_t e =
        t.data.empty() ? 0 : H5Dread(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data.data());
    if (e < 0) fail("cannot read dataset " + quoted(name));
    return t;
  }
  /// A time column (the root `time`, a replay group's time), whose length every other table of its
  /// group must have. `rows_as` (when the file has it) must declare as many rows: compared on the
  /// declared shapes, before anything is allocated. Then read in blocks of kTimeBlock rows, each checked
  /// finite and strictly increasing before the next is allocated: a declared length of compressible
  /// values (a constant time of 2·10⁸ rows deflates to ~1.5 MB, within kMaxCompression) is refused after
  /// one block instead of allocated whole.
  Table times(const std::string& name, const std::string& rows_as) const {
    const Dataset d(*this, name);
    const Shape sh = shape(d, name, 1, -1, "");
    if (!rows_as.empty() && has(rows_as)) {
      hsize_t dims[2];
      const int rank = declared(Dataset(*this, rows_as), dims);
      if (rank >= 1 && rank <= 2 && dims[0] != sh.rows)  // another rank: its own read says so
        fail("dataset " + quoted(rows_as) + " has " + std::to_string(dims[0]) + " rows, expected " +
             std::to_string(sh.rows) + " (the length of " + quoted(name) + "; truncated file?)");
    }
    constexpr hsize_t kTimeBlock = 1 << 16;
    Table t(1);
    const hid_t file_space = H5Dget_space(d.id);
    if (file_space < 0) fail("cannot read dataset " + quoted(name));
    struct SpaceCloser {
      hid_t s;
      ~SpaceCloser() { H5Sclose(s); }
    } closer{file_space};
    for (hsize_t start = 0; start < sh.rows; start += kTimeBlock) {
      const hsize_t n = std::min(kTimeBlock, sh.rows - start);
      t.data.resize(static_cast<size_t>(start + n));
      const hsize_t offset[2] = {start, 0}, count[2] = {n, 1};
      const hid_t mem = H5Screate_simple(1, &n, nullptr);
      const bool ok = H5Sselect_hyperslab(file_space, H5S_SELECT_SET, offset, nullptr, count, nullptr) >= 0 &&
                      H5Dread(d.id, H5T_NATIVE_DOUBLE, mem, file_space, H5P_DEFAULT, t.data.data() + start) >= 0;
      H5Sclose(mem);
      if (!ok) fail("cannot read dataset " + quoted(name));
      for (hsize_t i = start; i < start + n; ++i) {
        const double x = t.data[i];
        if (!std::isfinite(x) || (i > 0 && !(x > t.data[i - 1])))
          fail("dataset " + quoted(name) + " row " + std::to_string(i) + ": " + text(x) +
               (std::isfinite(x) ? " does not follow " + text(t.data[i - 1]) + " (time must increase)"
                                 : " is not a finite time"));
      }
    }
    return t;
  }
  /// A 1-D dataset of variable-length strings with `expected` entries (checked before reading).
  std::vector<std::string> strings(const std::string& name, int expected,
                                   const std::string& expected_of = "the joints of 'v'") const {
    const Dataset dataset(*this, name);
    const hid_t d = dataset.id;
    const hid_t type = H5Dget_type(d);
    const bool vlen = H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) > 0;
    const H5T_cset_t cset = H5Tget_cset(type);
    H5Tclose(type);
    if (!vlen) fail("dataset " + quoted(name) + " is not a list of strings");
    const hid_t s = H5Dget_space(d);
    hsize_t n = 0;
    const int rank = s < 0 ? -1 : H5Sget_simple_extent_ndims(s);
    if (rank == 1) H5Sget_simple_extent_dims(s, &n, nullptr);
    if (s >= 0) H5Sclose(s);
    if (rank != 1) fail("dataset " + quoted(name) + " has rank " + std::to_string(rank) + ", expected 1");
    if (expected < 0 ? n > kMaxColumns : n != static_cast<hsize_t>(expected))
      fail("dataset " + quoted(name) + " has " + std::to_string(n) + " entries, expected " +
           (expected < 0 ? "at most " + std::to_string(kMaxColumns) : std::to_string(expected)) + " (" + expected_of +
           ")");
    std::vector<char*> p(n, nullptr);
    const hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, cset);
    const hid_t ms = H5Screate_simple(1, &n, nullptr);
    const herr_t e = n == 0 ? 0 : H5Dread(d, mt, ms, H5S_ALL, H5P_DEFAULT, p.data());
    std::vector<std::string> out;
    if (e >= 0) {
      for (char* x : p) out.emplace_back(x ? x : "");
      H5Dvlen_reclaim(mt, ms, H5P_DEFAULT, p.data());
    }
    H5Sclose(ms);
    H5Tclose(mt);
    if (e < 0) fail("cannot read dataset " + quoted(name));
    return out;
  }
  /// Every value of `t` one of the integers lo..hi (a count or a code: the readers index and cast with it).
  void integers(const Table& t, const std::string& name, int lo, int hi) const {
    for (int i = 0; i < t.rows(); ++i) {
      const double x = t(i, 0);
      if (!(x >= lo && x <= hi && x == std::floor(x)))
        fail("dataset " + quoted(name) + " row " + std::to_string(i) + ": " + text(x) + " is not an integer in [" +
             std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
  }
  static std::string text(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", x);
    return buf;
  }
};

}  // namespace

struct ClipOutputBlocks::Impl {
  Hdf5QuietErrors quiet;  // before f: HDF5 quiet until the file is closed
  File f;
  int steps = 0;
  mutable std::map<std::string, int> checked;  // tables whose shape was checked: their columns
};

ClipOutputBlocks::ClipOutputBlocks(const std::string& path) : impl_(std::make_unique<Impl>()) {
  File& f = impl_->f;
  f.path = path;
  if (const std::string why = notRegularFileReason(path); !why.empty()) f.fail(why);
  f.id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f.id < 0) f.fail("cannot open as HDF5");
  const File::Dataset d(f, "time");
  impl_->steps = static_cast<int>(f.shape(d, "time", 1, -1, "").rows);
}

ClipOutputBlocks::~ClipOutputBlocks() = default;

int ClipOutputBlocks::steps() const { return impl_->steps; }

bool ClipOutputBlocks::has(const std::string& name) const { return impl_->f.has(name); }

void ClipOutputBlocks::read(const std::string& name, int cols, int first, int n, Table& t) const {
  const File& f = impl_->f;
  const File::Dataset d(f, name);
  if (!impl_->checked.count(name)) {
    f.shape(d, name, cols, impl_->steps, "time");
    impl_->checked[name] = cols;
  } else if (impl_->checked[name] != cols) {
    f.fail("dataset " + quoted(name) + " read with " + std::to_string(cols) + " columns, it has " +
           std::to_string(impl_->checked[name]));
  }
  if (first < 0 || n < 0 || first + n > impl_->steps)
    f.fail("rows " + std::to_string(first) + " to " + std::to_string(first + n) + " of " + quoted(name) +
           ": past its " + std::to_string(impl_->steps) + " rows");
  t = Table(cols);
  t.resizeRows(n);
  if (n == 0) return;
  const hid_t file_space = H5Dget_space(d.id);
  if (file_space < 0) f.fail("cannot read dataset " + quoted(name));
  hsize_t dims[2];
  const int rank = H5Sget_simple_extent_ndims(file_space);
  const hsize_t offset[2] = {static_cast<hsize_t>(first), 0};
  const hsize_t count[2] = {static_cast<hsize_t>(n), static_cast<hsize_t>(cols)};
  dims[0] = count[0];
  dims[1] = count[1];
  const hid_t mem = H5Screate_simple(rank, dims, nullptr);
  const bool ok = H5Sselect_hyperslab(file_space, H5S_SELECT_SET, offset, nullptr, count, nullptr) >= 0 &&
                  H5Dread(d.id, H5T_NATIVE_DOUBLE, mem, file_space, H5P_DEFAULT, t.data.data()) >= 0;
  H5Sclose(mem);
  H5Sclose(file_space);
  if (!ok)
    f.fail("cannot read rows " + std::to_string(first) + " to " + std::to_string(first + n) + " of dataset " +
           quoted(name));
}

ClipFile readClipOutput(const std::string& path) {
  const Hdf5QuietErrors quiet;  // before f: HDF5 quiet until the file is closed, the caller's handler back then
  File f;
  f.path = path;
  if (const std::string why = notRegularFileReason(path); !why.empty()) f.fail(why);  // a FIFO blocked H5Fopen
  f.id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f.id < 0) f.fail("cannot open as HDF5");
  ClipFile out;
  // String and number attributes of the root.
  const hid_t root = H5Gopen2(f.id, "/", H5P_DEFAULT);
  const int na = root < 0 ? 0 : static_cast<int>(H5Aget_num_attrs(root));
  try {
    for (int i = 0; i < na; ++i) {
      const hid_t a = H5Aopen_idx(root, static_cast<unsigned>(i));
      if (a < 0) continue;
      char name[256] = {0};
      H5Aget_name(a, sizeof name, name);
      std::string text;
      try {
        text = attrText(a, path + ": ", name);
      } catch (...) {
        H5Aclose(a);
        throw;
      }
      if (!text.empty()) out.attributes[name] = text;
      H5Aclose(a);
    }
  } catch (...) {
    H5Gclose(root);
    throw;
  }
  if (root >= 0) H5Gclose(root);
  if (out.attributes["format"] != "mrac clip output") f.fail("not an mrac clip output (no 'format' attribute)");
  ClipResult& r = out.result;
  if (!out.attributes.count("rate")) f.fail("attribute 'rate' is missing");
  r.rate = f.number(out.attributes["rate"], "attribute 'rate'");
  if (!(r.rate > 0 && r.rate <= kMaxRate))
    f.fail("attribute 'rate' is " + out.attributes["rate"] + ", expected a control rate in (0, " +
           File::text(kMaxRate) + "] Hz");
  if (out.attributes.count("lead_in")) {
    r.lead_in = f.number(out.attributes["lead_in"], "attribute 'lead_in'");
    if (!(r.lead_in >= 0 && std::isfinite(r.lead_in)))
      f.fail("attribute 'lead_in' is " + out.attributes["lead_in"] + ", expected a duration >= 0 s");
  }
  r.time = f.times("time", "q");  // finite and increasing, as long as q
  const int T = r.time.rows();
  r.q = f.table("q", -1, T);
  if (r.q.cols < 7)
    f.fail("dataset 'q' has " + std::to_string(r.q.cols) + " columns, expected 7 (the floating base) + the joints");
  const int nq = r.q.cols, nv = nq - 1, nj = nq - 7;
  r.joint_names = f.strings("joint_names", nj);
  r.v = f.table("v", nv, T);
  r.a = f.table("a", nv, T);
  r.tau = f.table("tau", nv, T);
  r.com = f.table("com", 3, T);
  r.zmp_reference = f.table("zmp/reference", 3, T);
  r.zmp_commanded = f.table("zmp/commanded", 3, T);
  r.zmp_output = f.table("zmp/output", 3, T);
  r.reference_supported = f.table("zmp/reference_supported", 1, T);
  r.reference_distance = f.table("zmp/reference_distance", 1, T);
  r.output_distance = f.table("zmp/output_distance", 1, T);
  r.f_net = f.table("zmp/net_wrench", 6, T);
  r.support = RunTable(f.table("support/polygon", 2 * kMaxSupportVertices, T));
  r.support_count = f.table("support/polygon_count", 1, T);
  r.support_shrunk = RunTable(f.table("support/shrunk", 2 * kMaxSupportVertices, T));
  r.support_shrunk_count = f.table("support/shrunk_count", 1, T);
  // The vertex counts index the polygon rows (feasibility, report page): integers 0..16, and the
  // vertices they count are finite (NaN pads only the columns past the count).
  const std::pair<const RunTable*, const Table*> polygons[2] = {{&r.support, &r.support_count},
                                                                {&r.support_shrunk, &r.support_shrunk_count}};
  const char* polygon_names[2] = {"support/polygon", "support/shrunk"};
  for (int p = 0; p < 2; ++p) {
    const RunTable& poly = *polygons[p].first;
    const Table& count = *polygons[p].second;
    f.integers(count, std::string(polygon_names[p]) + "_count", 0, kMaxSupportVertices);
    for (int i = 0; i < T; ++i)
      for (int c = 0; c < 2 * static_cast<int>(count(i, 0)); ++c)
        if (!std::isfinite(poly(i, c)))
          f.fail("dataset " + quoted(polygon_names[p]) + " row " + std::to_string(i) + ": vertex " +
                 std::to_string(c / 2) + " of " + File::text(count(i, 0)) + " is not finite");
  }
  r.torso_desired = f.table("torso/desired", 7, T);
  r.torso_modified = f.table("torso/modified", 7, T);
  r.delta = f.table("torso/delta", 6, T);
  out.has_link_poses = f.has("links");
  if (f.has("torso/preview")) r.preview = f.table("torso/preview", 3, T);  // absent in older files
  if (f.has("support/stance")) {  // --tasks stepping only
    r.stance = f.table("support/stance", 2, T);
    f.integers(r.stance, "support/stance", 0, 1);
  }
  const char* side[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const std::string g = std::string("feet/") + side[k] + "/";
    r.foot_force[k] = f.table(g + "force", 3, T);
    r.foot_moment_z[k] = f.table(g + "moment_z", 1, T);
    r.foot_zmp[k] = f.table(g + "zmp", 3, T);
    r.ankle_moment[k] = f.table(g + "ankle_moment", 3, T);
    r.foot_eta[k] = f.table(g + "eta", 1, T);
  }
  r.mode = f.table("status/mode", 1, T);
  f.integers(r.mode, "status/mode", 0, 2);
  r.flight = f.table("status/flight", 1, T);
  r.distribution_status = f.table("status/distribution", 1, T);
  f.integers(r.distribution_status, "status/distribution", 0, 5);
  r.modification_iterations = f.table("status/modification_iterations", 1, T);
  r.residual_paper = f.table("status/residual_paper", 1, T);
  r.residual_exact = f.table("status/residual_exact", 1, T);
  r.f_t_norm = f.table("status/f_t_norm", 1, T);
  if (f.has("reference/q")) {
    r.reference_q = f.table("reference/q", nq, T);
    r.reference_v = f.table("reference/v", nv, T);
    if (f.has("reference/a")) r.reference_a = f.table("reference/a", nv, T);  // absent in older files
    r.reference_tau = f.table("reference/tau", nv, T);
  }
  auto number = [&](const std::string& g, const char* name, double fallback = 0.0) {
    return f.numberAttr(g, name, fallback);
  };
  // A replay group: every series as long as the group's own time (the simulated steps).
  auto replay = [&](const std::string& g, verify::ReplayResult& rr, verify::CopAgreement& a) {
    verify::ReplaySeries& S = rr.series;
    S.time = f.times(g + "/time", g + "/cop");
    const int n = S.time.rows();
    const std::string len = g + "/time";
    S.cop = f.table(g + "/cop", 3, n, len);
    for (int k = 0; k < 2; ++k) {
      const std::string p = g + "/" + side[k] + "_";
      S.foot_cop[k] = f.table(p + "cop", 3, n, len);
      S.foot_force[k] = f.table(p + "force", 3, n, len);
      S.corners[k] = f.table(p + "corners", 1, n, len);
      S.slip[k] = f.table(p + "slip", 1, n, len);
    }
    S.base_height = f.table(g + "/pelvis_height", 1, n, len);
    S.base_tilt = f.table(g + "/pelvis_tilt", 1, n, len);
    S.base_error = f.table(g + "/pelvis_error", 1, n, len);
    S.tracking_error = f.table(g + "/tracking_error", 1, n, len);
    S.torque_use = f.table(g + "/torque_use", 1, n, len);
    rr.steps = n;
    auto parseVerdict = [](const std::string& text, verify::ReplayVerdict& v) {
      for (auto x : {verify::ReplayVerdict::Stands, verify::ReplayVerdict::Tips, verify::ReplayVerdict::Slides,
                     verify::ReplayVerdict::Falls})
        if (text == verify::replayVerdictName(x)) return v = x, true;
      return false;
    };
    const std::string verdict = f.stringAttr(g, "verdict");
    if (!parseVerdict(verdict, rr.verdict))
      f.fail(g + ": attribute 'verdict' is " + (verdict.empty() ? std::string("missing") : "not a replay verdict") +
             " (expected stands, tips, slides or falls)");
    const std::string reasons = f.stringAttr(g, "reasons");
    size_t b = 0;
    while (b < reasons.size()) {
      const size_t e = std::min(reasons.find('\n', b), reasons.size());
      rr.reasons.push_back(reasons.substr(b, e - b));
      b = e + 1;
    }
    a.median = number(g, "cop_agreement_median");
    a.p95 = number(g, "cop_agreement_p95");
    a.samples = n;
    rr.options.timestep = number(g, "timestep", rr.options.timestep);
    const std::string trials = f.stringAttr(g, "step_check");  // "TIMESTEP VERDICT" lines (hdf5_writer)
    for (size_t p = 0; p < trials.size();) {
      const size_t e = std::min(trials.find('\n', p), trials.size());
      const std::string line = trials.substr(p, e - p);
      const size_t sp = line.find(' ');
      verify::ReplayResult::StepTrial t;
      bool ok = sp != std::string::npos;
      if (ok) {
        char* end = nullptr;
        t.timestep = std::strtod(line.c_str(), &end);
        ok = end == line.c_str() + sp && std::isfinite(t.timestep) && t.timestep > 0 &&
             parseVerdict(line.substr(sp + 1), t.verdict);
      }
      if (!ok || rr.step_check.size() >= 8)
        f.fail(g + ": attribute 'step_check' line '" + line.substr(0, 40) +
               "' is not 'TIMESTEP VERDICT' (at most 8 lines)");
      rr.step_check.push_back(t);
      p = e + 1;
    }
    rr.step_converged = number(g, "step_converged", 1.0) != 0;
  };
  if (f.has("verify/filtered")) {
    verify::Verification v;
    v.simulator = withoutPrefix(f.stringAttr("verify", "simulator"), "MuJoCo ");  // the writer adds it
    replay("verify/filtered", v.filtered, v.filtered_agreement);
    if (f.has("verify/reference")) {
      v.has_reference = true;
      replay("verify/reference", v.reference, v.reference_agreement);
    }
    out.verification = std::move(v);
  }
  if (f.has("verify/closed_loop")) {
    const std::string g = "verify/closed_loop";
    verify::ClosedLoopResult c;
    replay(g, c.replay, c.output_agreement);
    c.simulator = withoutPrefix(f.stringAttr(g, "simulator"), "MuJoCo ");
    c.control_rate = number(g, "control_rate");
    const double substeps = number(g, "substeps");
    if (!(substeps >= 0 && substeps <= 1e9 && substeps == std::floor(substeps)))
      f.fail(g + ": attribute 'substeps' is " + File::text(substeps) + ", expected a count");
    c.substeps = static_cast<int>(substeps);
    c.support_margin = number(g, "support_margin");
    const std::string modification = f.stringAttr(g, "modification");
    if (modification == verify::modificationName(ModificationMode::Paper))
      c.modification = ModificationMode::Paper;
    else if (modification == verify::modificationName(ModificationMode::Exact))
      c.modification = ModificationMode::Exact;
    else if (!modification.empty())
      f.fail(g + ": attribute 'modification' is not a modification mode (expected paper or exact)");
    const std::string distribution = f.stringAttr(g, "distribution");
    bool known = distribution.empty();
    for (auto d : {DistributionMode::Auto, DistributionMode::Geometric, DistributionMode::Optimised})
      if (distribution == verify::distributionName(d)) c.distribution = d, known = true;
    if (!known)
      f.fail(g + ": attribute 'distribution' is not a distribution mode (expected auto, geometric or optimised)");
    c.filter_lost = number(g, "filter_lost") != 0;
    c.lost_time = number(g, "lost_time", -1);
    c.lost_reason = f.stringAttr(g, "lost_reason");
    c.reference_agreement.median = number(g, "reference_cop_agreement_median");
    c.reference_agreement.p95 = number(g, "reference_cop_agreement_p95");
    c.reference_agreement.samples = c.replay.series.time.rows();
    c.note = f.stringAttr(g, "note");
    verify::ClosedLoopSeries& F = c.filter;
    const int n = c.replay.series.time.rows();
    const std::string len = g + "/time";
    F.zmp_reference = f.table(g + "/zmp_reference", 3, n, len);
    F.zmp_commanded = f.table(g + "/zmp_commanded", 3, n, len);
    F.zmp_output = f.table(g + "/zmp_output", 3, n, len);
    F.output_distance = f.table(g + "/output_distance", 1, n, len);
    F.mode = f.table(g + "/mode", 1, n, len);
    f.integers(F.mode, g + "/mode", 0, 2);
    F.delta = f.table(g + "/delta", 6, n, len);
    F.torso_error = f.table(g + "/torso_error", 1, n, len);
    F.lift[0] = f.table(g + "/right_lift", 1, n, len);
    F.lift[1] = f.table(g + "/left_lift", 1, n, len);
    F.tau = f.table(g + "/tau", nj, n, len);
    out.closed_loop = std::move(c);
  }
  return out;
}

LinkPoses readLinkPoses(const std::string& path) {
  const Hdf5QuietErrors quiet;
  File f;
  f.path = path;
  if (const std::string why = notRegularFileReason(path); !why.empty()) f.fail(why);
  f.id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f.id < 0) f.fail("cannot open as HDF5");
  if (!f.has("links")) f.fail("group 'links' is missing (an output written before mrac recorded link poses)");
  LinkPoses out;
  out.names = f.strings("links/names", -1, "the links");
  const int B = static_cast<int>(out.names.size());
  if (B == 0) f.fail("dataset 'links/names' is empty");
  const int T = f.times("time", "q").rows();
  out.position = f.table("links/position", 3 * B, T);
  out.orientation = f.table("links/orientation", 4 * B, T);
  return out;
}

}  // namespace mrac::formats
