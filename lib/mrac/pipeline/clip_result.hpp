// The per-step record of one clip through the filter, as plain row-major tables (what the HDF5 and
// JSON writers and the feasibility report read). Filled by ClipRecorder, one row per control step.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mrac/filter/mrac_filter.hpp"
#include "mrac/table.hpp"

namespace mrac {

constexpr int kMaxSupportVertices = 2 * 8;  // per-step support polygon columns (x, y pairs), padded
constexpr int kRecordChunk = 1024;  // rows of a streamed record's chunk (RecordSink)

struct ClipResult;
struct FeasibilityOptions;
struct FeasibilityReport;
class FeasibilityAccumulator;

/// Where a streamed record's rows go as they are made (issue 18, docs/architecture.md "Streaming a long
/// clip"): formats/ appends them to the output's temporary HDF5 file. The record then holds in memory
/// only the tables keeps() names (what the report page and robot.csv read); its report is accumulated
/// chunk by chunk (FeasibilityAccumulator). Made by PipelineOptions::record_sink, one per filter run.
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// The next rows of every table (a ClipResult of 1 to kRecordChunk rows, the polygons included).
  virtual void append(const ClipResult& rows) = 0;
  /// Whether the in-memory record keeps table `t` of `r` (a ClipResult's own member).
  virtual bool keeps(const ClipResult& r, const Table& t) const = 0;
};

struct ClipResult {
  double rate = 0.0;
  double lead_in = 0.0;  // s of output before the clip's first frame (the blend from standing)
  double clip_end =
      0.0;  // s of output at the clip's last frame followed (then lead-out, return to standing, hold); 0: unknown
  std::vector<std::string> joint_names;  // nj, URDF joint order of the compiled model
  Table time{1};
  Table q, v, a, tau;  // nq, nv, nv, nv
  Table com{3};
  Table zmp_reference{3}, zmp_commanded{3}, zmp_output{3};
  Table reference_supported{1}, reference_distance{1}, output_distance{1};
  Table f_net{6};
  Table torso_desired{7}, torso_modified{7};  // [p (3), quaternion w x y z]
  Table delta{6};
  Table preview{3};  // the torso preview's part of delta's position (zero without it; empty in older files)
  Table foot_force[2] = {Table(3), Table(3)};
  Table foot_moment_z[2] = {Table(1), Table(1)};
  Table foot_zmp[2] = {Table(3), Table(3)};
  Table ankle_moment[2] = {Table(3), Table(3)};
  Table foot_eta[2] = {Table(1), Table(1)};
  Table mode{1}, flight{1}, distribution_status{1}, modification_iterations{1};
  Table residual_paper{1}, residual_exact{1}, f_t_norm{1};
  // The polygons as runs of equal rows (they change only when the support does; RunTable): read as
  // Tables are, written densely (formats/hdf5_writer: support/polygon, support/shrunk).
  RunTable support{2 * kMaxSupportVertices};
  Table support_count{1};
  RunTable support_shrunk{2 * kMaxSupportVertices};
  Table support_shrunk_count{1};
  // The unfiltered reference (the IK motion: positions, velocities, accelerations) and its torques
  // (FilterOptions::reference_torques); empty (0 rows) when not recorded. reference_a is also empty
  // in files written before it was recorded (formats/hdf5_reader).
  Table reference_q, reference_v, reference_a, reference_tau;  // nq, nv, nv, nv
  // Stepping (--tasks stepping): per step [right, left] 1 when the foot stands (the support is its sole,
  // or the hull of both); empty (0 rows) otherwise. Not among forEachTable's (filled after the record).
  Table stance{2};
  // Streamed (PipelineOptions::record_sink): every table is in the sink's file, and in memory only those
  // it keeps (the others have 0 rows); null: every table is here.
  std::shared_ptr<RecordSink> sink;

  int steps() const { return time.rows(); }

  /// f(Table&) (f(const Table&) on a const record) for every per-step table, in declaration order
  /// (reserving, chunking a record); the two polygons (RunTable) are not among them.
  template <typename F>
  void forEachTable(F&& f) {
    eachTable(*this, f);
  }
  template <typename F>
  void forEachTable(F&& f) const {
    eachTable(*this, f);
  }

 private:
  template <typename Self, typename F>
  static void eachTable(Self& r, F& f) {
    for (auto* t : {&r.time, &r.q, &r.v, &r.a, &r.tau, &r.com, &r.zmp_reference, &r.zmp_commanded, &r.zmp_output,
                    &r.reference_supported, &r.reference_distance, &r.output_distance, &r.f_net, &r.torso_desired,
                    &r.torso_modified, &r.delta, &r.preview})
      f(*t);
    for (int k = 0; k < 2; ++k)
      for (auto* t : {&r.foot_force[k], &r.foot_moment_z[k], &r.foot_zmp[k], &r.ankle_moment[k], &r.foot_eta[k]}) f(*t);
    for (auto* t : {&r.mode, &r.flight, &r.distribution_status, &r.modification_iterations, &r.residual_paper,
                    &r.residual_exact, &r.f_t_norm, &r.support_count, &r.support_shrunk_count, &r.reference_q,
                    &r.reference_v, &r.reference_a, &r.reference_tau})
      f(*t);
  }
};

/// Appends filter steps to a ClipResult.
class ClipRecorder {
 public:
  /// reference_motion false: record() leaves reference_q, v, a empty (the caller moves the reference's
  /// own tables in afterwards: processMotion); reference_tau is recorded either way.
  ClipRecorder(const Robot& robot, double rate, int expected_steps, bool reference_motion = true);
  /// Streamed: every row goes to `sink` a chunk of kRecordChunk rows at a time (reference q, v, a
  /// included), the report is accumulated over the chunks, and result() keeps only the sink's tables
  /// (reference_q not when !reference_motion: the caller moves it in). finish() before reading it.
  ClipRecorder(const Robot& robot, double rate, int expected_steps, bool reference_motion,
               std::shared_ptr<RecordSink> sink, double support_margin, const FeasibilityOptions& feasibility);
  ~ClipRecorder();
  ClipRecorder(const ClipRecorder&) = delete;
  ClipRecorder& operator=(const ClipRecorder&) = delete;
  /// One step; q_ref, v_ref, a_ref: the reference the filter was given (recorded when the step
  /// carries reference torques).
  void record(double t, const FilterStep& step, const Eigen::Ref<const VecX>& q_ref,
              const Eigen::Ref<const VecX>& v_ref, const Eigen::Ref<const VecX>& a_ref);
  ClipResult& result() { return r_; }
  const ClipResult& result() const { return r_; }
  bool streamed() const { return r_.sink != nullptr; }
  /// Streamed: the last rows to the sink, and the report of every row (assessFeasibility's, to the bit).
  FeasibilityReport finish();

 private:
  void flush();

  const Robot& robot_;
  Data data_;
  bool reference_motion_;
  ClipResult r_;
  ClipResult chunk_;  // streamed: the rows not yet in the sink (every table)
  std::vector<std::pair<const Table*, Table*>> kept_;  // streamed: chunk table → the record's, kept ones
  std::unique_ptr<FeasibilityAccumulator> report_;
};

}  // namespace mrac
