#include "mrac/formats/hdf5_writer.hpp"

#include <hdf5.h>
#include <unistd.h>
#include <Eigen/Geometry>

#include <fcntl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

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
  H5(const std::string& path, const std::string& shown) : shown_(shown) {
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
  Hdf5QuietErrors quiet_;  // first: quiet from the file's creation to its last close (hdf5_quiet.hpp)
  std::string shown_;
  hid_t file_ = -1;
  std::vector<hid_t> groups_;
};

std::string joinColumns(const std::vector<std::string>& c) {
  std::string s;
  for (size_t i = 0; i < c.size(); ++i) s += (i ? "," : "") + c[i];
  return s;
}

// links/: the world pose of every URDF link (the model's bodies and the links merged into them by fixed
// joints; the config's extra frames left out) at every step, from the forward kinematics of q; B links,
// position T x 3B (x y z of link 0, of link 1, ...), orientation T x 4B (w x y z, w >= 0). Written a
// block of rows at a time (the FK again per row for each dataset: 2 FK per step, no copy of the clip).
void writeLinkPoses(H5& h, const Robot& robot, const ClipResult& r) {
  const Model& m = robot.model;
  const int B = static_cast<int>(m.frames.size() - robot.config.extra_frames.size()), T = r.steps();
  if (B <= 0 || r.q.cols != m.nq) return;  // a record made by hand for another model
  const hid_t g = h.group("links");
  std::vector<std::string> names;
  for (int b = 0; b < B; ++b) names.push_back(m.frames[b].name);
  h.strings(g, "names", names);
  Data data(m);
  h.rows(g, "position", T, 3 * B, "m", "world position of each link in 'names': x y z per link (T x 3B)",
         [&](hsize_t first, hsize_t count, double* out) {
           for (hsize_t i = 0; i < count; ++i) {
             forwardKinematics(m, data, r.q[static_cast<int>(first + i)]);
             for (int b = 0; b < B; ++b) {
               const Vec3 p = framePlacement(m, data, b).p;
               for (int c = 0; c < 3; ++c) *out++ = p(c);
             }
           }
         });
  h.rows(g, "orientation", T, 4 * B, "-",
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

void writeAll(H5& h, const Robot& robot, const ClipResult& r, const OutputMetadata& meta) {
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

  h.table(root, "time", r.time, "s", "time of each control step");
  h.strings(root, "joint_names", r.joint_names);
  h.table(root, "q", r.q, "m, -, rad", "generalised positions; columns in attribute 'columns'");
  h.table(root, "v", r.v, "rad/s, m/s", "generalised velocities (base twist in base coordinates)");
  h.table(root, "a", r.a, "rad/s^2, m/s^2", "generalised accelerations (base spatial acceleration, base coordinates)");
  h.table(root, "tau", r.tau, "N m, N", "joint torques; the first six entries are the base residual f_t");
  {
    const std::string qc = joinColumns(positionColumns(m)), vc = joinColumns(velocityColumns(m));
    for (const char* n : {"q"}) {
      const hid_t d = H5Dopen2(root, n, H5P_DEFAULT);
      h.attr(d, "columns", qc);
      H5Dclose(d);
    }
    for (const char* n : {"v", "a", "tau"}) {
      const hid_t d = H5Dopen2(root, n, H5P_DEFAULT);
      h.attr(d, "columns", vc);
      H5Dclose(d);
    }
  }
  h.table(root, "com", r.com, "m", "centre of mass, world");

  const hid_t z = h.group("zmp");
  h.table(z, "reference", r.zmp_reference, "m", "ZMP of the reference motion (Algorithm 1)");
  h.table(z, "commanded", r.zmp_commanded, "m", "ZMP of the RAC command before modification");
  h.table(z, "output", r.zmp_output, "m", "ZMP of the output motion");
  h.table(z, "reference_supported", r.reference_supported, "", "1 when the reference needs a positive normal force");
  h.table(z, "reference_distance", r.reference_distance, "m", "signed distance to the shrunk support (< 0 inside)");
  h.table(z, "output_distance", r.output_distance, "m", "signed distance to the shrunk support (< 0 inside)");
  h.table(z, "net_wrench", r.f_net, "N m, N", "net ground wrench [n; f] about the world origin");

  const hid_t s = h.group("support");
  h.table(s, "polygon", r.support, "m", "support polygon per step: x0, y0, x1, y1, ... (NaN padded)");
  h.table(s, "polygon_count", r.support_count, "", "vertices of the support polygon");
  h.table(s, "shrunk", r.support_shrunk, "m", "support polygon shrunk by the safety margin (NaN padded)");
  h.table(s, "shrunk_count", r.support_shrunk_count, "", "vertices of the shrunk polygon");
  if (r.stance.rows() == r.steps() && r.steps() > 0)  // --tasks stepping: the contact schedule
    h.table(s, "stance", r.stance, "", "1 when the foot stands: right, left (the support is their soles' hull)");

  const hid_t t = h.group("torso");
  h.table(t, "desired", r.torso_desired, "m, -", "desired torso pose: x y z qw qx qy qz");
  h.table(t, "modified", r.torso_modified, "m, -", "modified torso pose tracked by the filter");
  h.table(t, "delta", r.delta, "rad, m", "modified minus desired: rotation vector, position");
  if (r.preview.rows() == r.steps())  // a record made without it (by hand) has none
    h.table(t, "preview", r.preview, "m", "the torso preview's part of delta's position (zero without the preview)");

  const hid_t f = h.group("feet");
  const char* side[2] = {"right", "left"};
  for (int k = 0; k < 2; ++k) {
    const hid_t g = h.group(std::string("feet/") + side[k]);
    h.table(g, "force", r.foot_force[k], "N", "foot force, world");
    h.table(g, "moment_z", r.foot_moment_z[k], "N m", "vertical moment about the foot ZMP");
    h.table(g, "zmp", r.foot_zmp[k], "m", "foot ZMP, world");
    h.table(g, "ankle_moment", r.ankle_moment[k], "N m", "ankle moment in the ankle frame (x roll, y pitch)");
    h.table(g, "eta", r.foot_eta[k], "", "share of the net force");
  }
  (void)f;

  const hid_t st = h.group("status");
  h.table(st, "mode", r.mode, "", "0 tracking, 1 modifying, 2 synchronising");
  h.table(st, "flight", r.flight, "", "1 when the motion needs the ground to pull");
  h.table(st, "distribution", r.distribution_status, "",
          "0 geometric, 1 optimised, 2 single_foot, 3 geometric_clamped, 4 optimiser_failed, 5 no_contact");
  h.table(st, "modification_iterations", r.modification_iterations, "", "");
  h.table(st, "residual_paper", r.residual_paper, "m", "ZMP error of one paper step (eq. 27)");
  h.table(st, "residual_exact", r.residual_exact, "m", "ZMP error of one exact step");
  h.table(st, "f_t_norm", r.f_t_norm, "N, N m", "torso residual of the final inverse dynamics");

  if (r.reference_q.rows() == r.steps() && r.steps() > 0) {
    const hid_t rf = h.group("reference");
    h.table(rf, "q", r.reference_q, "m, -, rad", "the unfiltered reference (IK) motion: generalised positions");
    h.table(rf, "v", r.reference_v, "rad/s, m/s", "the reference's generalised velocities");
    if (r.reference_a.rows() == r.steps())
      h.table(rf, "a", r.reference_a, "rad/s^2, m/s^2",
              "the reference's generalised accelerations (what the filter was given)");
    h.table(rf, "tau", r.reference_tau, "N m, N",
            "the reference's torques: ID with its ground wrench split between the feet (clamped to the soles)");
  }

  // Robot-ready trajectory: joint positions and velocities in URDF joint order.
  const hid_t rt = h.group("robot_trajectory");
  std::vector<std::string> names;
  for (int j : m.source_joint_order) names.push_back(m.joint_name[m.bodyOfJoint(j)]);
  h.strings(rt, "joint_names", names);
  const int T = r.steps(), nj = static_cast<int>(m.source_joint_order.size());
  // Copied a block of rows at a time from q and v (not a second copy of the clip).
  const auto joints = [&](const Table& tab, int offset) {
    return [&tab, offset, nj, &m](hsize_t first, hsize_t count, double* out) {
      for (hsize_t i = 0; i < count; ++i)
        for (int c = 0; c < nj; ++c)
          out[i * nj + c] = tab(static_cast<int>(first + i), offset + m.source_joint_order[c]);
    };
  };
  h.rows(rt, "q", T, nj, "rad", "joint positions at the control rate, URDF joint order", joints(r.q, 7));
  h.rows(rt, "v", T, nj, "rad/s", "joint velocities at the control rate, URDF joint order", joints(r.v, 6));
  h.attr(rt, "rate", r.rate);
  if (meta.link_poses) writeLinkPoses(h, robot, r);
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

void writeAll(H5& h, const Robot& robot, const ClipResult& r, const OutputMetadata& meta, const verify::Verification* v,
              const verify::ClosedLoopResult* closed_loop) {
  writeAll(h, robot, r, meta);
  if (!v && !closed_loop) return;
  const hid_t g = h.group("verify");
  if (v) {
    h.attr(g, "simulator", "MuJoCo " + std::string(v->simulator));
    writeReplay(h, "verify/filtered", v->filtered, v->filtered_agreement);
    if (v->has_reference) writeReplay(h, "verify/reference", v->reference, v->reference_agreement);
  }
  if (closed_loop) writeClosedLoop(h, *closed_loop);
}

}  // namespace

void writeHdf5(const std::string& path, const Robot& robot, const ClipResult& r, const OutputMetadata& meta,
               const verify::Verification* verification, const verify::ClosedLoopResult* closed_loop) {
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
