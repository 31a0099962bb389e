#include "mrac/pipeline/clip_result.hpp"

#include "mrac/com.hpp"
#include "mrac/pipeline/feasibility.hpp"

namespace mrac {

namespace {
Eigen::Matrix<double, 7, 1> poseRow(const Pose& X) {
  Eigen::Quaterniond q(X.R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  Eigen::Matrix<double, 7, 1> r;
  r << X.p, q.w(), q.x(), q.y(), q.z();
  return r;
}
void appendPolygon(RunTable& t, Table& count, const ConvexPolygon& p) {
  const int n = std::min(p.size(), kMaxSupportVertices);
  Eigen::Matrix<double, 2 * kMaxSupportVertices, 1> row;
  for (int k = 0; k < kMaxSupportVertices; ++k) {
    row(2 * k) = k < n ? p.vertex(k).x() : NAN;
    row(2 * k + 1) = k < n ? p.vertex(k).y() : NAN;
  }
  t.append(row);
  count.append(static_cast<double>(n));
}
}  // namespace

ClipRecorder::ClipRecorder(const Robot& robot, double rate, int expected, bool reference_motion)
    : robot_(robot), data_(robot.model), reference_motion_(reference_motion) {
  const Model& m = robot.model;
  r_.rate = rate;
  for (int j = 0; j < m.nj; ++j) r_.joint_names.push_back(m.joint_name[m.bodyOfJoint(j)]);
  r_.q = Table(m.nq);
  r_.v = Table(m.nv);
  r_.a = Table(m.nv);
  r_.tau = Table(m.nv);
  r_.reference_q = Table(m.nq);
  r_.reference_v = Table(m.nv);
  r_.reference_a = Table(m.nv);
  r_.reference_tau = Table(m.nv);
  // Every table at its final size up front: a table grown by doubling holds up to twice its rows, and
  // three times while it is copied to its next block (docs/performance.md "Memory per control step").
  r_.forEachTable([&](Table& t) {
    if (reference_motion_ || (&t != &r_.reference_q && &t != &r_.reference_v && &t != &r_.reference_a))
      t.reserve(expected);
  });
}

ClipRecorder::ClipRecorder(const Robot& robot, double rate, int expected, bool reference_motion,
                           std::shared_ptr<RecordSink> sink, double support_margin,
                           const FeasibilityOptions& feasibility)
    : ClipRecorder(robot, rate, 0, true) {
  // The chunk is the recorder's record (every table, kRecordChunk rows reserved); the kept tables of
  // the record proper are reserved at the clip's steps, the others stay empty.
  std::swap(chunk_, r_);
  r_.rate = rate;
  r_.joint_names = chunk_.joint_names;
  chunk_.forEachTable([](Table& t) { t.reserve(kRecordChunk); });
  std::vector<const Table*> from;
  chunk_.forEachTable([&](const Table& t) { from.push_back(&t); });
  size_t i = 0;
  r_.forEachTable([&](Table& t) {
    t.cols = from[i]->cols;
    const bool kept = sink->keeps(r_, t) && (reference_motion || &t != &r_.reference_q);
    if (kept) {
      t.reserve(expected);
      kept_.emplace_back(from[i], &t);
    }
    ++i;
  });
  r_.sink = std::move(sink);
  report_ = std::make_unique<FeasibilityAccumulator>(robot, rate, support_margin, feasibility);
}

ClipRecorder::~ClipRecorder() = default;

void ClipRecorder::flush() {
  if (chunk_.steps() == 0) return;
  report_->add(chunk_);
  r_.sink->append(chunk_);
  for (const auto& [from, to] : kept_) to->data.insert(to->data.end(), from->data.begin(), from->data.end());
  for (int i = 0; i < chunk_.steps(); ++i) {  // the polygons: their runs (a run across chunks stays one)
    r_.support.append(chunk_.support[i]);
    r_.support_shrunk.append(chunk_.support_shrunk[i]);
  }
  chunk_.forEachTable([](Table& t) { t.data.clear(); });  // the capacity kept
  for (RunTable* t : {&chunk_.support, &chunk_.support_shrunk}) {
    t->values.data.clear();
    t->begins.clear();
    t->count = 0;
  }
}

FeasibilityReport ClipRecorder::finish() {
  flush();
  return report_->finish();
}

void ClipRecorder::record(double t, const FilterStep& s, const Eigen::Ref<const VecX>& q_ref,
                          const Eigen::Ref<const VecX>& v_ref, const Eigen::Ref<const VecX>& a_ref) {
  if (r_.sink && chunk_.steps() == kRecordChunk) flush();
  ClipResult& r = r_.sink ? chunk_ : r_;
  if (s.tau_reference.size() == robot_.model.nv && r.reference_tau.rows() == r.time.rows()) {
    if (reference_motion_) {
      r.reference_q.append(q_ref);
      r.reference_v.append(v_ref);
      r.reference_a.append(a_ref);
    }
    r.reference_tau.append(s.tau_reference);
  }
  r.time.append(t);
  r.q.append(s.q);
  r.v.append(s.v);
  r.a.append(s.a);
  r.tau.append(s.tau);
  r.com.append(centerOfMass(robot_.model, data_, s.q));
  r.zmp_reference.append(s.zmp_reference.p);
  r.zmp_commanded.append(s.zmp_commanded.p);
  r.zmp_output.append(s.zmp_output.p);
  r.reference_supported.append(s.zmp_reference.supported ? 1.0 : 0.0);
  r.reference_distance.append(std::isfinite(s.reference_distance) ? s.reference_distance : NAN);
  r.output_distance.append(std::isfinite(s.output_distance) ? s.output_distance : NAN);
  r.f_net.append(s.zmp_output.f_net);
  r.torso_desired.append(poseRow(s.torso_desired.X));
  r.torso_modified.append(poseRow(s.torso_modified.X));
  r.delta.append(s.delta);
  r.preview.append(s.preview);
  for (int k = 0; k < 2; ++k) {
    const FootWrench& w = s.distribution.foot[k];
    r.foot_force[k].append(w.force);
    r.foot_moment_z[k].append(w.moment_z);
    r.foot_zmp[k].append(w.zmp);
    r.ankle_moment[k].append(w.ankle_moment);
    r.foot_eta[k].append(w.eta);
  }
  r.mode.append(static_cast<double>(static_cast<int>(s.mode)));
  r.flight.append(s.flight ? 1.0 : 0.0);
  r.distribution_status.append(static_cast<double>(static_cast<int>(s.distribution.status)));
  r.modification_iterations.append(static_cast<double>(s.modification_iterations));
  r.residual_paper.append(s.residual_paper);
  r.residual_exact.append(s.residual_exact);
  r.f_t_norm.append(s.f_t_norm);
  appendPolygon(r.support, r.support_count, s.support);
  appendPolygon(r.support_shrunk, r.support_shrunk_count, s.support_shrunk);
}

}  // namespace mrac
