// Hostile mrac outputs for the tests and the HDF5-reader fuzz harness (fuzz_h5.cpp): a small valid
// output written by writeHdf5 from a synthetic result (every table the format has, a PD verification
// and a closed loop), and mutations applied with the HDF5 library (replace a dataset with another
// shape or values, set one value, set or delete an attribute, delete a link). HDF5 itself is not
// robust to arbitrary bytes, so hostile files are built as HDF5 would write them.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/pipeline/feasibility.hpp"

namespace mrac::h5test {

inline void fill(Table& t, int rows, double (*f)(int row, int col)) {
  t.data.clear();
  for (int i = 0; i < rows; ++i)
    for (int c = 0; c < t.cols; ++c) t.data.push_back(f(i, c));
}

/// `steps` steps of a robot standing on a 20 x 10 cm support, its ZMP inside, every table the right shape.
inline ClipResult syntheticResult(const Robot& robot, int steps, double rate = 100) {
  const Model& m = robot.model;
  ClipResult r;
  r.rate = rate;
  r.lead_in = 0.0;
  for (int j = 0; j < m.nj; ++j) r.joint_names.push_back(m.joint_name[m.bodyOfJoint(j)]);
  for (int i = 0; i < steps; ++i) r.time.append(i / rate);
  r.q = Table(m.nq);
  for (int i = 0; i < steps; ++i) r.q.append(robot.standing_q);
  for (Table* t : {&r.v, &r.a, &r.tau, &r.reference_v, &r.reference_a, &r.reference_tau}) {
    *t = Table(m.nv);
    fill(*t, steps, [](int i, int c) { return 0.01 * ((i + c) % 5); });
  }
  r.reference_q = r.q;
  fill(r.com, steps, [](int, int c) { return c == 2 ? 0.6 : 0.01; });
  for (Table* t : {&r.zmp_reference, &r.zmp_commanded, &r.zmp_output})
    fill(*t, steps, [](int i, int c) { return c == 2 ? 0.0 : 0.01 * (i % 3); });
  fill(r.reference_supported, steps, [](int, int) { return 1.0; });
  fill(r.reference_distance, steps, [](int, int) { return -0.03; });
  fill(r.output_distance, steps, [](int, int) { return -0.03; });
  fill(r.f_net, steps, [](int, int c) { return c == 5 ? 500.0 : 0.0; });
  const double square[8] = {-0.1, -0.05, 0.1, -0.05, 0.1, 0.05, -0.1, 0.05};
  for (RunTable* t : {&r.support, &r.support_shrunk}) {
    *t = RunTable(2 * kMaxSupportVertices);
    VecX row(2 * kMaxSupportVertices);
    for (int c = 0; c < 2 * kMaxSupportVertices; ++c) row(c) = c < 8 ? square[c] : NAN;
    for (int i = 0; i < steps; ++i) t->append(row);
  }
  fill(r.support_count, steps, [](int, int) { return 4.0; });
  fill(r.support_shrunk_count, steps, [](int, int) { return 4.0; });
  for (Table* t : {&r.torso_desired, &r.torso_modified})
    fill(*t, steps, [](int, int c) { return c == 3 ? 1.0 : c == 2 ? 0.8 : 0.0; });
  fill(r.delta, steps, [](int i, int c) { return 0.001 * c * (i % 2); });
  for (int k = 0; k < 2; ++k) {
    fill(r.foot_force[k], steps, [](int, int c) { return c == 2 ? 250.0 : 5.0; });
    fill(r.foot_moment_z[k], steps, [](int, int) { return 0.1; });
    fill(r.foot_zmp[k], steps, [](int, int c) { return c == 2 ? 0.0 : 0.02; });
    fill(r.ankle_moment[k], steps, [](int, int) { return 0.5; });
    fill(r.foot_eta[k], steps, [](int, int) { return 0.5; });
  }
  fill(r.mode, steps, [](int i, int) { return static_cast<double>(i % 3); });
  fill(r.flight, steps, [](int, int) { return 0.0; });
  fill(r.distribution_status, steps, [](int i, int) { return static_cast<double>(i % 6); });
  fill(r.modification_iterations, steps, [](int i, int) { return static_cast<double>(i % 4); });
  for (Table* t : {&r.residual_paper, &r.residual_exact, &r.f_t_norm}) fill(*t, steps, [](int, int) { return 1e-4; });
  return r;
}

inline void syntheticReplay(verify::ReplayResult& rr, int steps, double rate) {
  verify::ReplaySeries& S = rr.series;
  for (int i = 0; i < steps; ++i) S.time.append(i / rate);
  fill(S.cop, steps, [](int, int c) { return c == 2 ? 0.0 : 0.01; });
  for (int k = 0; k < 2; ++k) {
    fill(S.foot_cop[k], steps, [](int, int) { return 0.02; });
    fill(S.foot_force[k], steps, [](int, int c) { return c == 2 ? 250.0 : 1.0; });
    fill(S.corners[k], steps, [](int, int) { return 4.0; });
    fill(S.slip[k], steps, [](int, int) { return 0.001; });
  }
  for (Table* t : {&S.base_height, &S.base_tilt, &S.base_error, &S.tracking_error, &S.torque_use})
    fill(*t, steps, [](int i, int) { return 0.01 * (1 + i % 3); });
  rr.steps = steps;
  rr.trajectory_steps = steps;
  rr.reasons = {"the pelvis stays up", "both soles flat"};
}

/// A valid output at `path` (writeHdf5 through its temporary name): `steps` steps on `robot`, the
/// report attribute from assessFeasibility with IK figures, a PD verification and a closed loop;
/// `robot_config` is recorded as the robot (what report and verify load); `verified` false: without
/// verify/.
inline void writeSeed(const std::string& path, const Robot& robot, const std::string& robot_config, int steps = 8,
                      bool verified = true) {
  const ClipResult r = syntheticResult(robot, steps);
  FeasibilityReport rep = assessFeasibility(robot, r, 0.015, FeasibilityOptions());
  rep.ik_available = true;
  rep.ik_hand_error_median[0] = 0.01, rep.ik_hand_error_median[1] = 0.02;
  rep.ik_hand_error_p95[0] = 0.03, rep.ik_hand_error_p95[1] = 0.04;
  rep.ik_min_capsule_distance = 0.05, rep.collision_margin = 0.01, rep.ik_not_converged = 1;
  rep.tasks = "upper_body", rep.tasks_requested = "auto", rep.tasks_reason = "stands in place";
  formats::OutputMetadata meta;
  meta.robot_name = robot.model.name;
  meta.robot_config = robot_config;
  meta.clip_path = "synthetic.bvh";
  meta.parameters_json = "{\"rate\": 100, \"speed\": 1.0, \"margin\": 0.015, \"friction\": 0.7}";
  meta.report_json = formats::reportJson(rep, "synthetic.bvh", robot.model.name);
  verify::Verification v;
  v.simulator = "3.0";
  syntheticReplay(v.filtered, steps, r.rate);
  v.has_reference = true;
  syntheticReplay(v.reference, steps, r.rate);
  verify::ClosedLoopResult cl;
  syntheticReplay(cl.replay, steps, r.rate);
  cl.simulator = "3.0";
  cl.control_rate = r.rate;
  cl.substeps = 10;
  cl.support_margin = 0.015;
  verify::ClosedLoopSeries& F = cl.filter;
  for (Table* t : {&F.zmp_reference, &F.zmp_commanded, &F.zmp_output})
    fill(*t, steps, [](int, int c) { return c == 2 ? 0.0 : 0.01; });
  fill(F.output_distance, steps, [](int, int) { return -0.02; });
  fill(F.mode, steps, [](int i, int) { return static_cast<double>(i % 3); });
  fill(F.delta, steps, [](int, int) { return 0.001; });
  fill(F.torso_error, steps, [](int, int) { return 0.002; });
  for (int k = 0; k < 2; ++k) fill(F.lift[k], steps, [](int, int) { return 0.0; });
  F.tau = Table(robot.model.nj);
  fill(F.tau, steps, [](int, int c) { return 0.1 * c; });
  formats::writeHdf5(path, robot, r, meta, verified ? &v : nullptr, verified ? &cl : nullptr);
}

// ---- Mutations (each returns false when HDF5 refused it: the file is then as before) --------------

/// Opens `path` for writing, without HDF5's error printing.
inline hid_t openForWriting(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  return H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
}

/// Replaces dataset `name` (made when absent; its group must exist) by a float64 dataset of shape
/// `dims` (rank 1 or 2) holding `values` repeated; `values` empty: declared only, never written (no
/// storage: HDF5 returns fill values).
inline bool replaceDataset(hid_t f, const std::string& name, std::vector<hsize_t> dims,
                           const std::vector<double>& values, hid_t type = H5T_IEEE_F64LE) {
  if (H5Lexists(f, name.c_str(), H5P_DEFAULT) > 0 && H5Ldelete(f, name.c_str(), H5P_DEFAULT) < 0) return false;
  const hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  if (s < 0) return false;
  const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_alloc_time(pl, H5D_ALLOC_TIME_LATE);
  const hid_t d = H5Dcreate2(f, name.c_str(), type, s, H5P_DEFAULT, pl, H5P_DEFAULT);
  H5Pclose(pl);
  bool ok = d >= 0;
  if (ok && !values.empty()) {
    const hssize_t n = H5Sget_simple_extent_npoints(s);
    ok = n >= 0 && n <= (1 << 24);
    if (ok && n > 0) {
      std::vector<double> all(static_cast<size_t>(n));
      for (size_t i = 0; i < all.size(); ++i) all[i] = values[i % values.size()];
      ok = H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data()) >= 0;
    }
  }
  if (d >= 0) H5Dclose(d);
  H5Sclose(s);
  return ok;
}

/// Replaces `name` by a chunked, deflated dataset of `dims` (rank 1 or 2, at most 2^31 values) holding
/// `value` everywhere: the first chunk written and compressed by HDF5, its bytes then written as every
/// other chunk (H5Dwrite_chunk), so a large declared length of compressible values fits a small file
/// (2·10⁸ rows of a constant: ~1.5 MB, within the reader's compression bound) and is made in milliseconds.
inline bool replaceDatasetDeflated(hid_t f, const std::string& name, std::vector<hsize_t> dims, double value) {
  if (dims.empty() || dims.size() > 2 || dims[0] == 0) return false;
  const hsize_t cols = dims.size() == 2 ? dims[1] : 1;
  if (cols == 0 || cols > (hsize_t(1) << 20) || static_cast<double>(dims[0]) * static_cast<double>(cols) > 2147483648.0)
    return false;  // a chunk holds a row at least: 2^20 columns is an 8 MB chunk
  if (H5Lexists(f, name.c_str(), H5P_DEFAULT) > 0 && H5Ldelete(f, name.c_str(), H5P_DEFAULT) < 0) return false;
  const hsize_t chunk_rows = std::min<hsize_t>(dims[0], std::max<hsize_t>(1, (hsize_t(1) << 20) / cols));
  const hsize_t chunk[2] = {chunk_rows, cols};
  const hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(pl, static_cast<int>(dims.size()), chunk);
  H5Pset_deflate(pl, 9);
  const hid_t d = H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, pl, H5P_DEFAULT);
  H5Pclose(pl);
  bool ok = d >= 0;
  if (ok) {  // the first chunk, through the filter
    const std::vector<double> block(static_cast<size_t>(chunk_rows * cols), value);
    const hsize_t start[2] = {0, 0};
    const hid_t mem = H5Screate_simple(static_cast<int>(dims.size()), chunk, nullptr);
    ok = H5Sselect_hyperslab(s, H5S_SELECT_SET, start, nullptr, chunk, nullptr) >= 0 &&
         H5Dwrite(d, H5T_NATIVE_DOUBLE, mem, s, H5P_DEFAULT, block.data()) >= 0;
    H5Sclose(mem);
  }
  hsize_t bytes = 0;
  const hsize_t origin[2] = {0, 0};
  if (ok) ok = H5Dget_chunk_storage_size(d, origin, &bytes) >= 0 && bytes > 0;
  std::vector<unsigned char> raw(static_cast<size_t>(bytes));
  uint32_t filters = 0;
  if (ok) ok = H5Dread_chunk(d, H5P_DEFAULT, origin, &filters, raw.data()) >= 0;
  for (hsize_t row = chunk_rows; ok && row < dims[0]; row += chunk_rows) {  // the same bytes, every chunk
    const hsize_t offset[2] = {row, 0};
    ok = H5Dwrite_chunk(d, H5P_DEFAULT, filters, offset, static_cast<size_t>(bytes), raw.data()) >= 0;
  }
  if (d >= 0) H5Dclose(d);
  H5Sclose(s);
  return ok;
}

/// The values and shape of a float dataset (empty when absent or not numeric).
inline std::vector<double> readDataset(hid_t f, const std::string& name, std::vector<hsize_t>* dims = nullptr) {
  std::vector<double> out;
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (d < 0) return out;
  const hid_t s = H5Dget_space(d);
  hsize_t dd[2] = {0, 1};
  const int rank = H5Sget_simple_extent_ndims(s);
  if (rank >= 1 && rank <= 2) {
    H5Sget_simple_extent_dims(s, dd, nullptr);
    if (dims) dims->assign(dd, dd + rank);
    const hsize_t n = dd[0] * (rank == 2 ? dd[1] : 1);
    if (n <= (1u << 24)) {
      out.resize(n);
      if (n && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) out.clear();
    }
  }
  H5Sclose(s);
  H5Dclose(d);
  return out;
}

/// Sets the value at (row, col) of an existing dataset, its shape kept.
inline bool setValue(hid_t f, const std::string& name, hsize_t row, hsize_t col, double x) {
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (d < 0) return false;
  const hid_t s = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(s);
  hsize_t dims[2] = {0, 1};
  bool ok =
      rank >= 1 && rank <= 2 && H5Sget_simple_extent_dims(s, dims, nullptr) >= 0 && row < dims[0] && col < dims[1];
  if (ok) {
    const hsize_t start[2] = {row, col}, count[2] = {1, 1}, one = 1;
    H5Sselect_hyperslab(s, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t ms = H5Screate_simple(1, &one, nullptr);
    ok = H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, s, H5P_DEFAULT, &x) >= 0;
    H5Sclose(ms);
  }
  H5Sclose(s);
  H5Dclose(d);
  return ok;
}

inline bool deleteAttr(hid_t f, const std::string& object, const std::string& name) {
  return H5Aexists_by_name(f, object.c_str(), name.c_str(), H5P_DEFAULT) > 0 &&
         H5Adelete_by_name(f, object.c_str(), name.c_str(), H5P_DEFAULT) >= 0;
}

/// Sets attribute `name` of `object` ("/" the root) to `n` copies of a value of `type` (a number
/// type) read from `value` as double.
inline bool setNumberAttr(hid_t f, const std::string& object, const std::string& name, double value,
                          hid_t type = H5T_IEEE_F64LE, hsize_t n = 1) {
  deleteAttr(f, object, name);
  const hid_t s = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate_by_name(f, object.c_str(), name.c_str(), type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const std::vector<double> v(n, value);
  const bool ok = a >= 0 && H5Awrite(a, H5T_NATIVE_DOUBLE, v.data()) >= 0;
  if (a >= 0) H5Aclose(a);
  H5Sclose(s);
  return ok;
}

/// Sets attribute `name` of `object` to a variable-length string (`fixed`: a fixed-length one).
inline bool setStringAttr(hid_t f, const std::string& object, const std::string& name, const std::string& value,
                          bool fixed = false) {
  deleteAttr(f, object, name);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, fixed ? std::max<size_t>(1, value.size()) : H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  if (fixed) H5Tset_strpad(t, H5T_STR_NULLPAD);  // as h5py writes fixed-length strings
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate_by_name(f, object.c_str(), name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = value.c_str();
  std::string padded = value;
  padded.resize(std::max<size_t>(1, value.size()), '\0');
  const bool ok = a >= 0 && (fixed ? H5Awrite(a, t, padded.data()) : H5Awrite(a, t, &p)) >= 0;
  if (a >= 0) H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
  return ok;
}

/// A string attribute's text (empty when absent).
inline std::string stringAttr(hid_t f, const std::string& object, const std::string& name) {
  if (H5Aexists_by_name(f, object.c_str(), name.c_str(), H5P_DEFAULT) <= 0) return std::string();
  const hid_t a = H5Aopen_by_name(f, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  std::string out;
  if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) > 0) {
    char* v = nullptr;
    if (H5Aread(a, t, &v) >= 0 && v) {
      out = v;
      H5free_memory(v);
    }
  }
  H5Tclose(t);
  H5Aclose(a);
  return out;
}

inline bool deleteLink(hid_t f, const std::string& name) {
  return H5Lexists(f, name.c_str(), H5P_DEFAULT) > 0 && H5Ldelete(f, name.c_str(), H5P_DEFAULT) >= 0;
}

}  // namespace mrac::h5test
