#include "mrac/formats/hdf5_writer.hpp"

#include <hdf5.h>
#include <unistd.h>
#include <Eigen/Geometry>

#include <fcntl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>

#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/hdf5_quiet.hpp"
#include "mrac/kinematics.hpp"

namespace mrac::formats {

namespace fs = std::filesystem;

std::vector<std::string> positionColumns(const Model& m) {
  std::vector<std::string> c = {"base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz"};
  for (int j = 0; j < m.nj; ++j) c.push_back(m.joint_name[m.bodyOfJoint(j)]);
  return c;
}
std::vector<std::string> velocityColumns(const Model& m) {
  std::vector<std::string> c = {"base_wx", "base_wy", "base_wz", "base_vx", "base_vy", "base_vz"};
  for (int j = 0; j < m.nj; ++j) c.push_back(m.joint_name[m.bodyOfJoint(j)]);
  return c;
}

namespace {

// A file whose close failed (a full disk) stays half-closed inside HDF5, and the library's own exit
// handler (H5_term_library) then dereferences it: SIGSEGV after the error was reported. Every file
// mrac opens is closed by its owner, so the exit handler is not needed: turned off before the library
// is first used (a static initialiser of the writer, linked in every program that writes).
const bool kNoHdf5AtExit = [] {
  H5dont_atexit();
  return true;
}();

// The system's reason of the innermost HDF5 error with one ("... errno = 28, error message = 'No space
// left on device'"), else a guess.
herr_t findSystemError(unsigned, const H5E_error2_t* e, void* out) {
  std::string& reason = *static_cast<std::string*>(out);
  if (e && e->desc && reason.empty()) {
    const char* m = std::strstr(e->desc, "error message = '");
    if (m) {
      m += std::strlen("error message = '");
      const char* end = std::strchr(m, '\'');
      reason.assign(m, end ? static_cast<size_t>(end - m) : std::strlen(m));
    }
  }
  return 0;
}
std::string hdf5Reason() {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, findSystemError, &reason);
  return reason.empty() ? "disk full or read-only?" : reason;
}

// Which datasets are gzip-compressed (with the shuffle filter), at level 1: only those that compress
// by 10× or more (the NaN-padded support polygons, counts, status codes, the torso poses, time).
// The dense per-step doubles (q, v, a, tau, ZMPs, forces) compress by 1.1–2.2× only, and deflating
// them cost more than the whole pipeline; they are stored chunked but uncompressed
// (docs/performance.md "Output phase").
constexpr unsigned kDeflateLevel = 1;
bool compressible(const std::string& name) {
  for (const char* n : {"time", "polygon", "polygon_count", "shrunk", "shrunk_count", "desired", "modified", "delta",
                        "preview", "reference_supported", "mode", "flight", "distribution", "modification_iterations",
                        "residual_paper", "residual_exact", "corners", "stance"})
    if (name == n) return true;
  return false;
}

class H5 {
 public:
  /// quiet false: the caller keeps HDF5 quiet around each use instead (a file open across other work,
  /// Hdf5Stream: the settings put back in the order they were taken).
  H5(const std::string& path, const std::string& shown, bool quiet = true) : shown_(shown) {
    if (quiet) quiet_.emplace();
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file_ < 0) throw OutputError(shown + ": cannot create the HDF5 file: " + hdf5Reason());
  }
  ~H5() {
    for (auto it = groups_.rbegin(); it != groups_.rend(); ++it) H5Gclose(*it);
    if (file_ >= 0) H5Fclose(file_);
  }
  void close() {
    for (auto it = groups_.rbegin(); it != groups_.rend(); ++it) H5Gclose(*it);
    groups_.clear();
    paths_.clear();
    const herr_t e = H5Fclose(file_);
    file_ = -1;  // closed or not, never closed again (the destructor)
    if (e < 0) throw OutputError(shown_ + ": cannot close the HDF5 file: " + hdf5Reason());
  }
  hid_t group(const std::string& name) {
    const hid_t g = H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    check(g, "group " + name);
    groups_.push_back(g);
    return g;
  }
  hid_t root() const { return file_; }
  /// The group at `path` ("" the root; "feet/right"), created with its parents on first use.
  hid_t at(const std::string& path) {
    if (path.empty()) return file_;
    for (const auto& [p, g] : paths_)
      if (p == path) return g;
    const size_t slash = path.rfind('/');
    if (slash != std::string::npos) at(path.substr(0, slash));
    const hid_t g = group(path);
    paths_.emplace_back(path, g);
    return g;
  }

  void attr(hid_t obj, const std::string& name, const std::string& value) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    const hid_t s = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT);
    const char* p = value.c_str();
    const herr_t e = a < 0 ? -1 : H5Awrite(a, t, &p);
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
    check(e, "attribute " + name);
  }
  void attr(hid_t obj, const std::string& name, double value) {
    const hid_t s = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t e = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_DOUBLE, &value);
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    check(e, "attribute " + name);
  }
  void strings(hid_t loc, const std::string& name, const std::vector<std::string>& v) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    const hsize_t n = v.size();
    const hid_t s = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(loc, name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<const char*> p;
    for (const auto& x : v) p.push_back(x.c_str());
    const herr_t e = d < 0 ? -1 : (n ? H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) : 0);
    if (d >= 0) H5Dclose(d);
    H5Sclose(s);
    H5Tclose(t);
    check(e, "dataset " + name);
  }
  /// A (rows x cols) double dataset, chunked and compressed; cols == 1 writes a 1-D dataset.
  hid_t table(hid_t loc, const std::string& name, const double* data, hsize_t rows, hsize_t cols,
              const std::string& units, const std::string& description) {
    const int rank = cols == 1 ? 1 : 2;
    const hsize_t dims[2] = {rows, cols};
    const hid_t s = H5Screate_simple(rank, dims, nullptr);
    const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
    if (rows > 0) {
      const hsize_t chunk[2] = {std::min<hsize_t>(rows, 1024), cols};
      H5Pset_chunk(pl, rank, chunk);
      if (compressible(name)) {
        H5Pset_shuffle(pl);
        H5Pset_deflate(pl, kDeflateLevel);
      }
    }
    const hid_t d = H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, pl, H5P_DEFAULT);
    const herr_t e = d < 0 ? -1 : (rows ? H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : 0);
    H5Pclose(pl);
    H5Sclose(s);
    check(e, "dataset " + name);
    if (!units.empty()) attr(d, "units", units);
    if (!description.empty()) attr(d, "description", description);
    check(H5Dclose(d), "dataset " + name);  // the chunks are written here
    return 0;
  }
  /// The same, its rows made by `fill(first, count, out)` (row-major, count ≤ 1024 rows at a time) and
  /// written chunk by chunk: a table derived from the clip without a copy of its size.
  template <typename Fill>
  void rows(hid_t loc, const std::string& name, hsize_t rows, hsize_t cols, const std::string& units,
            const std::string& description, Fill&& fill) {
    const hsize_t block = 1024;  // the chunk's rows (table())
    const int rank = cols == 1 ? 1 : 2;
    const hsize_t dims[2] = {rows, cols};
    const hid_t s = H5Screate_simple(rank, dims, nullptr);
    const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
    if (rows > 0) {
      const hsize_t chunk[2] = {std::min<hsize_t>(rows, block), cols};
      H5Pset_chunk(pl, rank, chunk);
      if (compressible(name)) {
        H5Pset_shuffle(pl);
        H5Pset_deflate(pl, kDeflateLevel);
      }
    }
    const hid_t d = H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, pl, H5P_DEFAULT);
    herr_t e = d < 0 ? -1 : 0;
    std::vector<double> buf(static_cast<size_t>(std::min(rows, block) * cols));
    for (hsize_t first = 0; e >= 0 && first < rows; first += block) {
      const hsize_t count[2] = {std::min(block, rows - first), cols}, start[2] = {first, 0};
      fill(first, count[0], buf.data());
      const hid_t mem = H5Screate_simple(rank, count, nullptr);
      e = H5Sselect_hyperslab(s, H5S_SELECT_SET, start, nullptr, count, nullptr);
      if (e >= 0) e = H5Dwrite(d, H5T_NATIVE_DOUBLE, mem, s, H5P_DEFAULT, buf.data());
      H5Sclose(mem);
    }
    H5Pclose(pl);
    H5Sclose(s);
    if (e < 0 && d >= 0) H5Dclose(d);
    check(e, "dataset " + name);
    if (!units.empty()) attr(d, "units", units);
    if (!description.empty()) attr(d, "description", description);
    check(H5Dclose(d), "dataset " + name);
  }
  void table(hid_t loc, const std::string& name, const Table& t, const std::string& units,
             const std::string& description) {
    table(loc, name, t.data.data(), static_cast<hsize_t>(t.rows()), static_cast<hsize_t>(t.cols), units, description);
  }
  /// A table of runs (ClipResult's polygons), written densely a block of rows at a time: the same
  /// dataset, chunks and values as the dense table's.
  void table(hid_t loc, const std::string& name, const RunTable& t, const std::string& units,
             const std::string& description) {
    rows(loc, name, static_cast<hsize_t>(t.rows()), static_cast<hsize_t>(t.cols), units, description,
         [&](hsize_t first, hsize_t count, double* out) {
           t.copyRows(static_cast<int>(first), static_cast<int>(count), out);
         });
  }
  void check(long e, const std::string& what) const {
    if (e < 0) throw OutputError(shown_ + ": HDF5 could not write " + what + ": " + hdf5Reason());
  }

 private:
  std::optional<Hdf5QuietErrors> quiet_;  // first: quiet from the file's creation to its last close (hdf5_quiet.hpp)
  std::string shown_;
  hid_t file_ = -1;
  std::vector<hid_t> groups_;
  std::vector<std::pair<std::string, hid_t>> paths_;  // at()'s groups (also in groups_)
};

std::string joinColumns(const std::vector<std::string>& c) {
  std::string s;
  for (size_t i = 0; i < c.size(); ++i) s += (i ? "," : "") + c[i];
  return s;
}

// The per-step tables of a record, in the file's layout: e.table(group, name, table, units, description)
// and e.rows(group, name, rows, cols, units, description, fill) for each dataset, from the record `r`
// (the whole clip: WholeTables; or the next rows of a streamed one: Hdf5Stream). The datasets derived
// from q are made a block at a time:
// links/: the world pose of every URDF link (the model's bodies and the links merged into them by fixed
// joints; the config's extra frames left out) at every step, from the forward kinematics of q; B links,
// position T x 3B (x y z of link 0, of link 1, ...), orientation T x 4B (w x y z, w >= 0). Written a
// block of rows at a time (the FK again per row for each dataset: 2 FK per step, no copy of the clip).
// robot_trajectory/q, v: copied a block of rows at a time from q and v (not a second copy of the clip).
int linkCount(const Robot& robot, const ClipResult& r) {
  const Model& m = robot.model;
  const int B = static_cast<int>(m.frames.size() - robot.config.extra_frames.size());
  return B > 0 && r.q.cols == m.nq ? B : 0;  // 0: a record made by hand for another model
}

template <typename E>
void recordTables(E& e, const Robot& robot, const ClipResult& r, bool link_poses) {
  const Model& m = robot.model;
  e.table("", "time", r.time, "s", "time of each control step");
  e.table("", "q", r.q, "m, -, rad", "generalised positions; columns in attribute 'columns'");
  e.table("", "v", r.v, "rad/s, m/s", "generalised velocities (base twist in base coordinates)");
  e.table("", "a", r.a, "rad/s^2, m/s^2", "generalised accelerations (base spatial acceleration, base coordinates)");
  e.table("", "tau", r.tau, "N m, N", "joint torques; the first six entries are the base residual f_t");
  e.table("", "com", r.com, "m", "centre of mass, world");

  e.table("zmp", "reference", r.zmp_reference, "m", "ZMP of the reference motion (Algorithm 1)");
  e.table("zmp", "commanded", r.zmp_commanded, "m", "ZMP of the RAC command before modification");
  e.table("zmp", "output", r.zmp_output, "m", "ZMP of the output motion");
  e.table("zmp", "reference_supported", r.reference_supported, "",
          "1 when the reference needs a positive normal force");
  e.table("zmp", "reference_distance", r.reference_distance, "m", "signed distance to the shrunk support (< 0 inside)");
  e.table("zmp", "output_distance", r.output_distance, "m", "signed distance to the shrunk support (< 0 inside)");
  e.table("zmp", "net_wrench", r.f_net, "N m, N", "net ground wrench [n; f] about the world origin");

  e.table("support", "polygon", r.support, "m", "support polygon per step: x0, y0, x1, y1, ... (NaN padded)");
  e.table("support", "polygon_count", r.support_count, "", "vertices of the support polygon");
  e.table("support", "shrunk", r.support_shrunk, "m", "support polygon shrunk by the safety margin (NaN padded)");
  e.table("support", "shrunk_count", r.support_shrunk_count, "", "vertices of the shrunk polygon");
  if (r.stance.rows() == r.steps() && r.steps() > 0)  // --tasks stepping: the contact schedule
    e.table("support", "stance", r.stance, "",
            "1 when the foot stands: right, left (the support is their soles' hull)");

  e.table("torso", "desired", r.torso_desired, "m, -", "desired torso pose: x y z qw qx qy qz");
  e.table("torso", "modified", r.torso_modified, "m, -", "modified torso pose tracked by the filter");
  e.table("torso", "delta", r.delta, "rad, m", "modified minus desired: rotation vector, position");
  if (r.preview.rows() == r.steps())  // a record made without it (by hand) has none
    e.table("torso", "preview", r.preview, "m",
            "the torso preview's part of delta's position (zero without the preview)");

  const char* side[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const std::string g = std::string("feet/") + side[k];
    e.table(g, "force", r.foot_force[k], "N", "foot force, world");
    e.table(g, "moment_z", r.foot_moment_z[k], "N m", "vertical moment about the foot ZMP");
    e.table(g, "zmp", r.foot_zmp[k], "m", "foot ZMP, world");
    e.table(g, "ankle_moment", r.ankle_moment[k], "N m", "ankle moment in the ankle frame (x roll, y pitch)");
    e.table(g, "eta", r.foot_eta[k], "", "share of the net force");
  }

  e.table("status", "mode", r.mode, "", "0 tracking, 1 modifying, 2 synchronising");
  e.table("status", "flight", r.flight, "", "1 when the motion needs the ground to pull");
  e.table("status", "distribution", r.distribution_status, "",
          "0 geometric, 1 optimised, 2 single_foot, 3 geometric_clamped, 4 optimiser_failed, 5 no_contact");
  e.table("status", "modification_iterations", r.modification_iterations, "", "");
  e.table("status", "residual_paper", r.residual_paper, "m", "ZMP error of one paper step (eq. 27)");
  e.table("status", "residual_exact", r.residual_exact, "m", "ZMP error of one exact step");
  e.table("status", "f_t_norm", r.f_t_norm, "N, N m", "torso residual of the final inverse dynamics");

  if (r.reference_q.rows() == r.steps() && r.steps() > 0) {
    e.table("reference", "q", r.reference_q, "m, -, rad",
            "the unfiltered reference (IK) motion: generalised positions");
    e.table("reference", "v", r.reference_v, "rad/s, m/s", "the reference's generalised velocities");
    if (r.reference_a.rows() == r.steps())
      e.table("reference", "a", r.reference_a, "rad/s^2, m/s^2",
              "the reference's generalised accelerations (what the filter was given)");
    e.table("reference", "tau", r.reference_tau, "N m, N",
            "the reference's torques: ID with its ground wrench split between the feet (clamped to the soles)");
  }

  // Robot-ready trajectory: joint positions and velocities in URDF joint order.
  const int T = r.steps(), nj = static_cast<int>(m.source_joint_order.size());
  const auto joints = [&](const Table& tab, int offset) {
    return [&tab, offset, nj, &m](hsize_t first, hsize_t count, double* out) {
      for (hsize_t i = 0; i < count; ++i)
        for (int c = 0; c < nj; ++c)
          out[i * nj + c] = tab(static_cast<int>(first + i), offset + m.source_joint_order[c]);
    };
  };
  e.rows("robot_trajectory", "q", T, nj, "rad", "joint positions at the control rate, URDF joint order",
         joints(r.q, 7));
  e.rows("robot_trajectory", "v", T, nj, "rad/s", "joint velocities at the control rate, URDF joint order",
         joints(r.v, 6));

  const int B = link_poses ? linkCount(robot, r) : 0;
  if (B == 0) return;
  Data data(m);
  e.rows("links", "position", T, 3 * B, "m", "world position of each link in 'names': x y z per link (T x 3B)",
         [&](hsize_t first, hsize_t count, double* out) {
           for (hsize_t i = 0; i < count; ++i) {
             forwardKinematics(m, data, r.q[static_cast<int>(first + i)]);
             for (int b = 0; b < B; ++b) {
               const Vec3 p = framePlacement(m, data, b).p;
               for (int c = 0; c < 3; ++c) *out++ = p(c);
             }
           }
         });
  e.rows("links", "orientation", T, 4 * B, "-",
         "world orientation of each link in 'names': quaternion w x y z (Hamilton, w >= 0) per link (T x 4B)",
         [&](hsize_t first, hsize_t count, double* out) {
           for (hsize_t i = 0; i < count; ++i) {
             forwardKinematics(m, data, r.q[static_cast<int>(first + i)]);
             for (int b = 0; b < B; ++b) {
               Eigen::Quaterniond Q(framePlacement(m, data, b).R);
               Q.normalize();
               if (Q.w() < 0) Q.coeffs() *= -1.0;
               *out++ = Q.w(), *out++ = Q.x(), *out++ = Q.y(), *out++ = Q.z();
             }
           }
         });
}

// recordTables of a whole record, each dataset written at once.
struct WholeTables {
  H5& h;
  template <typename T>
  void table(const std::string& g, const std::string& name, const T& t, const std::string& units,
             const std::string& description) {
    h.table(h.at(g), name, t, units, description);
  }
  template <typename Fill>
  void rows(const std::string& g, const std::string& name, hsize_t rows, hsize_t cols, const std::string& units,
            const std::string& description, Fill&& fill) {
    h.rows(h.at(g), name, rows, cols, units, description, fill);
  }
};

// What is not a per-step table: the root's attributes, the names, the columns of q, v, a, tau.
void writeRest(H5& h, const Robot& robot, const ClipResult& r, const OutputMetadata& meta) {
  const Model& m = robot.model;
  const hid_t root = h.root();
  h.attr(root, "format", "mrac clip output");
  h.attr(root, "format_version", 1.0);
  h.attr(root, "mrac_version", meta.mrac_version);
  h.attr(root, "robot", meta.robot_name);
  h.attr(root, "robot_config", meta.robot_config);
  h.attr(root, "robot_config_sha256", meta.config_sha256);
  h.attr(root, "urdf", meta.urdf_path);
  h.attr(root, "urdf_sha256", meta.urdf_sha256);
  h.attr(root, "clip", meta.clip_path);
  h.attr(root, "clip_sha256", meta.clip_sha256);
  h.attr(root, "rate", r.rate);
  h.attr(root, "lead_in", r.lead_in);
  h.attr(root, "quaternion_convention", "w, x, y, z (Hamilton), R_WB of the base link");
  h.attr(root, "spatial_convention", "Featherstone: angular first; base velocity in base coordinates");
  h.attr(root, "parameters", meta.parameters_json);
  h.attr(root, "report", meta.report_json);
  h.strings(root, "joint_names", r.joint_names);
  const std::string qc = joinColumns(positionColumns(m)), vc = joinColumns(velocityColumns(m));
  for (const char* n : {"q", "v", "a", "tau"}) {
    const hid_t d = H5Dopen2(root, n, H5P_DEFAULT);
    h.check(d, std::string("dataset ") + n);
    h.attr(d, "columns", n[0] == 'q' ? qc : vc);
    H5Dclose(d);
  }
  const hid_t rt = h.at("robot_trajectory");
  std::vector<std::string> names;
  for (int j : m.source_joint_order) names.push_back(m.joint_name[m.bodyOfJoint(j)]);
  h.strings(rt, "joint_names", names);
  h.attr(rt, "rate", r.rate);
  if (const int B = meta.link_poses ? linkCount(robot, r) : 0; B > 0) {
    std::vector<std::string> links;
    for (int b = 0; b < B; ++b) links.push_back(m.frames[b].name);
    h.strings(h.at("links"), "names", links);
  }
}

void writeAll(H5& h, const Robot& robot, const ClipResult& r, const OutputMetadata& meta) {
  WholeTables e{h};
  recordTables(e, robot, r, meta.link_poses);
  writeRest(h, robot, r, meta);
}

hid_t writeReplay(H5& h, const std::string& group, const verify::ReplayResult& rr, const verify::CopAgreement& a) {
  const hid_t g = h.group(group);
  const verify::ReplaySeries& S = rr.series;
  h.attr(g, "verdict", verify::replayVerdictName(rr.verdict));
  std::string reasons;
  for (const auto& x : rr.reasons) reasons += (reasons.empty() ? "" : "\n") + x;
  h.attr(g, "reasons", reasons);
  h.attr(g, "cop_agreement_median", a.median);
  h.attr(g, "cop_agreement_p95", a.p95);
  h.attr(g, "timestep", rr.options.timestep);
  if (!rr.step_check.empty()) {  // "TIMESTEP VERDICT" per line, coarsest first (verify/step_check.hpp)
    std::string trials;
    for (const auto& t : rr.step_check) {
      char b[64];
      std::snprintf(b, sizeof b, "%.17g %s", t.timestep, verify::replayVerdictName(t.verdict));
      trials += (trials.empty() ? "" : "\n") + std::string(b);
    }
    h.attr(g, "step_check", trials);
    h.attr(g, "step_converged", rr.step_converged ? 1.0 : 0.0);
  }
  h.table(g, "time", S.time, "s", "time of each simulated output step");
  h.table(g, "cop", S.cop, "m", "centre of pressure of all sole contacts (MuJoCo contact forces), world");
  const char* side[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const std::string f = std::string(side[k]) + "_";
    h.table(g, f + "cop", S.foot_cop[k], "m", "centre of pressure of the foot's contacts, world");
    h.table(g, f + "force", S.foot_force[k], "N", "contact force on the foot, world");
    h.table(g, f + "corners", S.corners[k], "", "sole corners on the floor");
    h.table(g, f + "slip", S.slip[k], "m", "horizontal sole displacement since the start");
  }
  h.table(g, "pelvis_height", S.base_height, "m", "simulated pelvis height");
  h.table(g, "pelvis_tilt", S.base_tilt, "rad", "angle of the pelvis z axis to the vertical");
  h.table(g, "pelvis_error", S.base_error, "rad", "pelvis orientation error to the replayed trajectory");
  h.table(g, "tracking_error", S.tracking_error, "rad, m", "largest joint tracking error");
  h.table(g, "torque_use", S.torque_use, "", "largest |applied torque| / URDF effort limit");
  return g;
}

// verify/closed_loop: the measured series as the PD replays', at the control rate, and what the
// filter computed from the measured state beside them.
void writeClosedLoop(H5& h, const verify::ClosedLoopResult& c) {
  const hid_t g = writeReplay(h, "verify/closed_loop", c.replay, c.output_agreement);
  h.attr(g, "simulator", "MuJoCo " + c.simulator);
  h.attr(g, "control_rate", c.control_rate);
  h.attr(g, "substeps", static_cast<double>(c.substeps));
  h.attr(g, "support_margin", c.support_margin);
  h.attr(g, "modification", verify::modificationName(c.modification));
  h.attr(g, "distribution", verify::distributionName(c.distribution));
  h.attr(g, "filter_lost", c.filter_lost ? 1.0 : 0.0);
  h.attr(g, "lost_time", c.lost_time);
  h.attr(g, "lost_reason", c.lost_reason);
  h.attr(g, "reference_cop_agreement_median", c.reference_agreement.median);
  h.attr(g, "reference_cop_agreement_p95", c.reference_agreement.p95);
  h.attr(g, "note", c.note);
  const verify::ClosedLoopSeries& F = c.filter;
  h.table(g, "zmp_reference", F.zmp_reference, "m",
          "ZMP of the reference (desired) motion, from the measured state's filter step");
  h.table(g, "zmp_commanded", F.zmp_commanded, "m", "ZMP of the filter's command before modification");
  h.table(g, "zmp_output", F.zmp_output, "m", "ZMP of the filter's output (the modified ZMP)");
  h.table(g, "output_distance", F.output_distance, "m",
          "signed distance of the output ZMP to the shrunk support (< 0 inside)");
  h.table(g, "mode", F.mode, "", "0 tracking, 1 modifying, 2 synchronising");
  h.table(g, "delta", F.delta, "rad, m", "torso modification: rotation vector, position");
  h.table(g, "torso_error", F.torso_error, "m", "measured pelvis position to the filter's modified torso");
  h.table(g, "right_lift", F.lift[0], "m", "highest sole corner above the floor");
  h.table(g, "left_lift", F.lift[1], "m", "highest sole corner above the floor");
  h.table(g, "tau", F.tau, "N m, N", "applied joint torques (model joint order, joint_names)");
}

void writeVerify(H5& h, const verify::Verification* v, const verify::ClosedLoopResult* closed_loop) {
  if (!v && !closed_loop) return;
  const hid_t g = h.group("verify");
  if (v) {
    h.attr(g, "simulator", "MuJoCo " + std::string(v->simulator));
    writeReplay(h, "verify/filtered", v->filtered, v->filtered_agreement);
    if (v->has_reference) writeReplay(h, "verify/reference", v->reference, v->reference_agreement);
  }
  if (closed_loop) writeClosedLoop(h, *closed_loop);
}

void writeAll(H5& h, const Robot& robot, const ClipResult& r, const OutputMetadata& meta, const verify::Verification* v,
              const verify::ClosedLoopResult* closed_loop) {
  writeAll(h, robot, r, meta);
  writeVerify(h, v, closed_loop);
}

// A record streamed into the temporary of its output (issue 18): the datasets of recordTables made
// extendible (chunks of kRecordChunk rows, the same filters) and each chunk of rows appended as the
// filter makes it; finish() writes the rest (writeRest, verify/) and renames the file into place.
class Hdf5Stream final : public RecordSink {
 public:
  Hdf5Stream(const std::string& path, int n, const Robot& robot, bool link_poses, StreamKeep keep)
      : path_(path), tmp_(path, n), robot_(robot), link_poses_(link_poses), keep_(keep) {
    Hdf5QuietErrors quiet;  // around each call, not for the record's lifetime: several records are alive at once
    h_ = std::make_unique<H5>(tmp_.path(), path, false);
  }
  // A record not written (a discarded filter run, an error before writeHdf5): its temporary removed
  // (tmp_, after h_ closed the file); nothing thrown from here.
  ~Hdf5Stream() override {
    Hdf5QuietErrors quiet;
    for (const Set& x : sets_) H5Dclose(x.d);
    h_.reset();
  }

  void append(const ClipResult& rows) override {
    if (!h_) throw OutputError(path_ + ": the streamed record was written already");
    Hdf5QuietErrors quiet;
    recordTables(*this, robot_, rows, link_poses_);
    steps_ += rows.steps();
  }
  bool keeps(const ClipResult& r, const Table& t) const override {
    // time: the steps (and the snapshots' times); the page and robot.csv read the finished .h5.
    return &t == &r.time || (keep_.q && &t == &r.q) || (keep_.v && &t == &r.v) || (keep_.a && &t == &r.a) ||
           (keep_.tau && &t == &r.tau);
  }
  const std::string& path() const { return path_; }

  // recordTables' emitter: each dataset made on the first chunk, then extended by each.
  void table(const std::string& g, const std::string& name, const Table& t, const std::string& units,
             const std::string& description) {
    add(g, name, t.data.data(), static_cast<hsize_t>(t.rows()), static_cast<hsize_t>(t.cols), units, description);
  }
  void table(const std::string& g, const std::string& name, const RunTable& t, const std::string& units,
             const std::string& description) {
    buf_.resize(static_cast<size_t>(t.rows()) * static_cast<size_t>(t.cols));
    t.copyRows(0, t.rows(), buf_.data());
    add(g, name, buf_.data(), static_cast<hsize_t>(t.rows()), static_cast<hsize_t>(t.cols), units, description);
  }
  template <typename Fill>
  void rows(const std::string& g, const std::string& name, hsize_t rows, hsize_t cols, const std::string& units,
            const std::string& description, Fill&& fill) {
    buf_.resize(static_cast<size_t>(rows * cols));
    fill(0, rows, buf_.data());
    add(g, name, buf_.data(), rows, cols, units, description);
  }

  void finish(const ClipResult& r, const OutputMetadata& meta, const verify::Verification* v,
              const verify::ClosedLoopResult* closed_loop) {
    if (!h_) throw OutputError(path_ + ": the streamed record was written already");
    Hdf5QuietErrors quiet;
    if (steps_ != r.steps())
      throw std::logic_error(path_ + ": the streamed record has " + std::to_string(steps_) + " rows, the record " +
                             std::to_string(r.steps()));
    if (steps_ == 0) {  // nothing streamed (lost at the first step): the empty datasets, as writeAll's
      WholeTables e{*h_};
      recordTables(e, robot_, r, link_poses_ && meta.link_poses);
    }
    closeSets();
    writeRest(*h_, robot_, r, meta);
    writeVerify(*h_, v, closed_loop);
    h_->close();
    h_.reset();
    tmp_.commit();
  }

 private:
  struct Set {
    std::string key;
    hid_t d;
    hsize_t rows;
  };
  void add(const std::string& g, const std::string& name, const double* data, hsize_t rows, hsize_t cols,
           const std::string& units, const std::string& description) {
    const std::string key = g + "/" + name;
    const int rank = cols == 1 ? 1 : 2;
    Set* set = nullptr;
    for (Set& x : sets_)
      if (x.key == key) set = &x;
    if (!set) {
      const hsize_t dims[2] = {0, cols}, max[2] = {H5S_UNLIMITED, cols}, chunk[2] = {kRecordChunk, cols};
      const hid_t s = H5Screate_simple(rank, dims, max);
      const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
      H5Pset_chunk(pl, rank, chunk);
      if (compressible(name)) {
        H5Pset_shuffle(pl);
        H5Pset_deflate(pl, kDeflateLevel);
      }
      // No chunk cache: each append is whole chunks (the last one partial, once), written through; a
      // cache of the default 1 MB per dataset would hold up to 3 chunks of each of the ~50 datasets.
      const hid_t ap = H5Pcreate(H5P_DATASET_ACCESS);
      H5Pset_chunk_cache(ap, H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 0, H5D_CHUNK_CACHE_W0_DEFAULT);
      const hid_t d = H5Dcreate2(h_->at(g), name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, pl, ap);
      const std::string why = d < 0 ? hdf5Reason() : "";  // before the next call clears HDF5's error stack
      H5Pclose(ap);
      H5Pclose(pl);
      H5Sclose(s);
      if (d < 0) throw OutputError(path_ + ": HDF5 could not write dataset " + name + ": " + why);
      sets_.push_back({key, d, 0});
      set = &sets_.back();
      if (!units.empty()) h_->attr(d, "units", units);
      if (!description.empty()) h_->attr(d, "description", description);
    }
    if (rows == 0) return;
    const hsize_t size[2] = {set->rows + rows, cols}, start[2] = {set->rows, 0}, count[2] = {rows, cols};
    herr_t e = H5Dset_extent(set->d, size);
    const hid_t fs = e < 0 ? -1 : H5Dget_space(set->d);
    const hid_t mem = H5Screate_simple(rank, count, nullptr);
    if (fs < 0) e = -1;
    if (e >= 0) e = H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
    if (e >= 0) e = H5Dwrite(set->d, H5T_NATIVE_DOUBLE, mem, fs, H5P_DEFAULT, data);
    const std::string why = e < 0 ? hdf5Reason() : "";  // before the next call clears HDF5's error stack
    H5Sclose(mem);
    if (fs >= 0) H5Sclose(fs);
    if (e < 0) throw OutputError(path_ + ": HDF5 could not write dataset " + name + ": " + why);
    set->rows += rows;
  }
  void closeSets() {
    std::string why;
    for (const Set& x : sets_)
      if (H5Dclose(x.d) < 0 && why.empty()) why = hdf5Reason();  // the first failure's reason
    sets_.clear();
    if (!why.empty()) throw OutputError(path_ + ": HDF5 could not write the streamed datasets: " + why);
  }

  std::string path_;
  TempFile tmp_;
  std::unique_ptr<H5> h_;
  const Robot& robot_;
  bool link_poses_;
  StreamKeep keep_;
  std::vector<Set> sets_;
  std::vector<double> buf_;
  int steps_ = 0;
};

}  // namespace

std::function<std::shared_ptr<RecordSink>()> hdf5RecordSinks(const std::string& path, const Robot& robot,
                                                             bool link_poses, StreamKeep keep) {
  auto made = std::make_shared<int>(0);
  return [path, &robot, link_poses, keep, made]() -> std::shared_ptr<RecordSink> {
    return std::make_shared<Hdf5Stream>(path, (*made)++, robot, link_poses, keep);
  };
}

void writeHdf5(const std::string& path, const Robot& robot, const ClipResult& r, const OutputMetadata& meta,
               const verify::Verification* verification, const verify::ClosedLoopResult* closed_loop) {
  if (r.sink) {  // streamed: the tables are in the sink's temporary already
    auto* stream = dynamic_cast<Hdf5Stream*>(r.sink.get());
    if (!stream || stream->path() != path)
      throw std::logic_error(path + ": the record was streamed elsewhere: its tables are not all in memory");
    stream->finish(r, meta, verification, closed_loop);
    return;
  }
  TempFile tmp(path);  // removed on an error, and on SIGINT/SIGTERM/SIGHUP
  {
    H5 h(tmp.path(), path);
    writeAll(h, robot, r, meta, verification, closed_loop);
    h.close();
  }
  tmp.commit();
}

void writeFileAtomic(const std::string& path, const std::string& text) {
  TempFile tmp(path);
  const int fd = ::open(tmp.path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(withSystemReason(path + ": cannot create", errno));
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      throw OutputError(withSystemReason(path + ": write failed (disk full?)", err));
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) throw OutputError(withSystemReason(path + ": write failed (disk full?)", errno));
  tmp.commit();
}

}  // namespace mrac::formats
