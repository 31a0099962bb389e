#include "mrac/formats/hdf5_reader.hpp"

#include "mrac/formats/regular_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace mrac::formats {

namespace {

// A string or floating-point attribute as text (floats to full precision); empty for other types.
std::string attrText(hid_t a) {
  std::string out;
  const hid_t t = H5Aget_type(a);
  if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) > 0) {
    char* v = nullptr;
    const hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(t));
    if (H5Aread(a, mt, &v) >= 0 && v) {
      out = v;
      H5free_memory(v);
    }
    H5Tclose(mt);
  } else if (H5Tget_class(t) == H5T_FLOAT) {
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
    const std::string out = attrText(a);
    H5Aclose(a);
    return out;
  }
  Table table(const std::string& name, int expected_cols = -1) const {
    const hid_t d = H5Dopen2(id, name.c_str(), H5P_DEFAULT);
    if (d < 0) fail("dataset '" + name + "' is missing (not an mrac output?)");
    const hid_t s = H5Dget_space(d);
    hsize_t dims[2] = {0, 1};
    const int rank = H5Sget_simple_extent_dims(s, dims, nullptr);
    H5Sclose(s);
    if (rank < 1 || rank > 2) {
      H5Dclose(d);
      fail("dataset '" + name + "' has rank " + std::to_string(rank) + ", expected 1 or 2");
    }
    const int cols = rank == 1 ? 1 : static_cast<int>(dims[1]);
    if (expected_cols >= 0 && cols != expected_cols) {
      H5Dclose(d);
      fail("dataset '" + name + "' has " + std::to_string(cols) + " columns, expected " + std::to_string(expected_cols));
    }
    Table t(cols);
    t.data.resize(static_cast<size_t>(dims[0]) * cols);
    const herr_t e = t.data.empty() ? 0 : H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data.data());
    H5Dclose(d);
    if (e < 0) fail("cannot read dataset '" + name + "'");
    return t;
  }
};

}  // namespace

ClipFile readClipOutput(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  File f;
  f.path = path;
  if (const std::string why = notRegularFileReason(path); !why.empty()) f.fail(why);  // a FIFO blocked H5Fopen
  f.id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f.id < 0) f.fail("cannot open as HDF5");
  ClipFile out;
  // String attributes of the root.
  const hid_t root = H5Gopen2(f.id, "/", H5P_DEFAULT);
  const int na = root < 0 ? 0 : static_cast<int>(H5Aget_num_attrs(root));
  for (int i = 0; i < na; ++i) {
    const hid_t a = H5Aopen_idx(root, static_cast<unsigned>(i));
    char name[256];
    H5Aget_name(a, sizeof name, name);
    const std::string text = attrText(a);
    if (!text.empty()) out.attributes[name] = text;
    H5Aclose(a);
  }
  if (root >= 0) H5Gclose(root);
  if (out.attributes["format"] != "mrac clip output") f.fail("not an mrac clip output (no 'format' attribute)");
  ClipResult& r = out.result;
  r.rate = std::stod(out.attributes["rate"]);
  if (out.attributes.count("lead_in")) r.lead_in = std::stod(out.attributes["lead_in"]);
  r.time = f.table("time", 1);
  r.q = f.table("q");
  r.v = f.table("v");
  r.a = f.table("a", r.v.cols);
  r.tau = f.table("tau", r.v.cols);
  r.com = f.table("com", 3);
  r.zmp_reference = f.table("zmp/reference", 3);
  r.zmp_commanded = f.table("zmp/commanded", 3);
  r.zmp_output = f.table("zmp/output", 3);
  r.reference_supported = f.table("zmp/reference_supported", 1);
  r.reference_distance = f.table("zmp/reference_distance", 1);
  r.output_distance = f.table("zmp/output_distance", 1);
  r.f_net = f.table("zmp/net_wrench", 6);
  r.support = f.table("support/polygon", 2 * kMaxSupportVertices);
  r.support_count = f.table("support/polygon_count", 1);
  r.support_shrunk = f.table("support/shrunk", 2 * kMaxSupportVertices);
  r.support_shrunk_count = f.table("support/shrunk_count", 1);
  r.torso_desired = f.table("torso/desired", 7);
  r.torso_modified = f.table("torso/modified", 7);
  r.delta = f.table("torso/delta", 6);
  const char* side[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const std::string g = std::string("feet/") + side[k] + "/";
    r.foot_force[k] = f.table(g + "force", 3);
    r.foot_moment_z[k] = f.table(g + "moment_z", 1);
    r.foot_zmp[k] = f.table(g + "zmp", 3);
    r.ankle_moment[k] = f.table(g + "ankle_moment", 3);
    r.foot_eta[k] = f.table(g + "eta", 1);
  }
  r.mode = f.table("status/mode", 1);
  r.flight = f.table("status/flight", 1);
  r.distribution_status = f.table("status/distribution", 1);
  r.modification_iterations = f.table("status/modification_iterations", 1);
  r.residual_paper = f.table("status/residual_paper", 1);
  r.residual_exact = f.table("status/residual_exact", 1);
  r.f_t_norm = f.table("status/f_t_norm", 1);
  if (f.has("reference/q")) {
    r.reference_q = f.table("reference/q", r.q.cols);
    r.reference_v = f.table("reference/v", r.v.cols);
    if (f.has("reference/a")) r.reference_a = f.table("reference/a", r.v.cols);  // absent in older files
    r.reference_tau = f.table("reference/tau", r.v.cols);
  }
  auto number = [&](const std::string& g, const char* name, double fallback = 0.0) {
    const std::string text = f.stringAttr(g, name);
    return text.empty() ? fallback : std::stod(text);
  };
  auto replay = [&](const std::string& g, verify::ReplayResult& rr, verify::CopAgreement& a) {
    verify::ReplaySeries& S = rr.series;
    S.time = f.table(g + "/time", 1);
    S.cop = f.table(g + "/cop", 3);
    const char* side[2] = {"right", "left"};
    for (int k = 0; k < 2; ++k) {
      const std::string p = g + "/" + side[k] + "_";
      S.foot_cop[k] = f.table(p + "cop", 3);
      S.foot_force[k] = f.table(p + "force", 3);
      S.corners[k] = f.table(p + "corners", 1);
      S.slip[k] = f.table(p + "slip", 1);
    }
    S.base_height = f.table(g + "/pelvis_height", 1);
    S.base_tilt = f.table(g + "/pelvis_tilt", 1);
    S.base_error = f.table(g + "/pelvis_error", 1);
    S.tracking_error = f.table(g + "/tracking_error", 1);
    S.torque_use = f.table(g + "/torque_use", 1);
    rr.steps = S.time.rows();
    const std::string verdict = f.stringAttr(g, "verdict");
    for (auto x : {verify::ReplayVerdict::Stands, verify::ReplayVerdict::Tips, verify::ReplayVerdict::Slides,
                   verify::ReplayVerdict::Falls})
      if (verdict == verify::replayVerdictName(x)) rr.verdict = x;
    const std::string reasons = f.stringAttr(g, "reasons");
    size_t b = 0;
    while (b < reasons.size()) {
      const size_t e = std::min(reasons.find('\n', b), reasons.size());
      rr.reasons.push_back(reasons.substr(b, e - b));
      b = e + 1;
    }
    const std::string med = f.stringAttr(g, "cop_agreement_median"), p95 = f.stringAttr(g, "cop_agreement_p95");
    a.median = med.empty() ? 0.0 : std::stod(med);
    a.p95 = p95.empty() ? 0.0 : std::stod(p95);
    a.samples = S.time.rows();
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
    c.substeps = static_cast<int>(number(g, "substeps"));
    c.support_margin = number(g, "support_margin");
    if (f.stringAttr(g, "modification") == "paper") c.modification = ModificationMode::Paper;
    for (auto d : {DistributionMode::Auto, DistributionMode::Geometric, DistributionMode::Optimised})
      if (f.stringAttr(g, "distribution") == verify::distributionName(d)) c.distribution = d;
    c.filter_lost = number(g, "filter_lost") != 0;
    c.lost_time = number(g, "lost_time", -1);
    c.lost_reason = f.stringAttr(g, "lost_reason");
    c.reference_agreement.median = number(g, "reference_cop_agreement_median");
    c.reference_agreement.p95 = number(g, "reference_cop_agreement_p95");
    c.reference_agreement.samples = c.replay.series.time.rows();
    c.note = f.stringAttr(g, "note");
    verify::ClosedLoopSeries& F = c.filter;
    F.zmp_reference = f.table(g + "/zmp_reference", 3);
    F.zmp_commanded = f.table(g + "/zmp_commanded", 3);
    F.zmp_output = f.table(g + "/zmp_output", 3);
    F.output_distance = f.table(g + "/output_distance", 1);
    F.mode = f.table(g + "/mode", 1);
    F.delta = f.table(g + "/delta", 6);
    F.torso_error = f.table(g + "/torso_error", 1);
    F.lift[0] = f.table(g + "/right_lift", 1);
    F.lift[1] = f.table(g + "/left_lift", 1);
    F.tau = f.table(g + "/tau", r.q.cols - 7);
    for (const Table* t : {&F.zmp_reference, &F.zmp_output, &F.mode, &F.tau})
      if (t->rows() != c.replay.series.time.rows()) f.fail("verify/closed_loop: datasets have different lengths");
    out.closed_loop = std::move(c);
  }
  const int T = r.time.rows();
  for (const Table* t : {&r.q, &r.v, &r.zmp_output, &r.mode})
    if (t->rows() != T) f.fail("datasets have different lengths (truncated file?)");
  return out;
}

}  // namespace mrac::formats
