// The recorded output resampled for the exports (export.hpp ExportMotion).
#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "mrac/formats/export.hpp"

namespace mrac::formats {

namespace {

Eigen::Quaterniond baseQuat(const Eigen::Ref<const VecX>& q) { return Eigen::Quaterniond(q(3), q(4), q(5), q(6)); }

// Row i of a velocity-like table (v, a, tau: the base's 6 entries in body coordinates) with its base
// part in world-aligned coordinates (rotated by R_WB of q row i).
VecX worldAligned(const Table& t, int i, const Eigen::Quaterniond& Q) {
  VecX x = t[i];
  const Mat3 R = Q.toRotationMatrix();
  x.head<3>() = R * x.head<3>();
  x.segment<3>(3) = R * x.segment<3>(3);
  return x;
}

}  // namespace

ExportMotion exportMotion(const ClipResult& r, const FeasibilityReport& rep, double fps) {
  const int T = r.steps();
  if (T == 0) throw std::invalid_argument("the output has no steps");
  if (!(r.rate > 0 && std::isfinite(r.rate))) throw std::invalid_argument("the output has no valid rate");
  if (fps == 0) fps = r.rate;
  if (!(fps > 0 && fps <= kMaxExportFps))
    throw std::invalid_argument("export rate " + std::to_string(fps) + " Hz is outside (0, " +
                                std::to_string(static_cast<int>(kMaxExportFps)) + "] Hz");
  const int nq = r.q.cols, nv = r.v.cols;
  const int nj = static_cast<int>(r.joint_names.size());
  if (nq != 7 + nj || nv != 6 + nj || r.q.rows() != T || r.v.rows() != T || r.a.rows() != T || r.a.cols != nv ||
      r.tau.rows() != T || r.tau.cols != nv)
    throw std::invalid_argument("the output's q, v, a, tau do not match its " + std::to_string(nj) + " joint names");

  ExportMotion m;
  m.fps = fps;
  m.source_rate = r.rate;
  m.lead_in = r.lead_in;
  m.clip_start = rep.clip_start;
  m.usable_until = rep.usable_until;
  m.clip_end = clipEnd(rep);
  m.stopped = rep.stopped;
  m.joint_names = r.joint_names;
  m.q = Table(nq);
  m.v = Table(nv);
  m.a = Table(nv);
  m.tau = Table(nv);
  if (fps == r.rate) {  // the rows as recorded
    m.time = r.time;
    m.q = r.q;
    m.v = r.v;
    m.a = r.a;
    m.tau = r.tau;
    return m;
  }
  // Row k at the recorded sample position u = k rate / fps (exact for the samples themselves).
  const double ratio = r.rate / fps;
  const long long n = static_cast<long long>(std::floor((T - 1) / ratio + 1e-9)) + 1;
  for (long long k = 0; k < n; ++k) {
    const double u = static_cast<double>(k) * r.rate / fps;
    int i = static_cast<int>(std::floor(u + 1e-9));
    double f = u - i;
    if (i >= T - 1) i = T - 1, f = 0;
    if (std::abs(f) < 1e-9) f = 0;
    if (f == 0) {
      m.time.append(r.time(i, 0));
      m.q.push_back(r.q[i]);
      m.v.push_back(r.v[i]);
      m.a.push_back(r.a[i]);
      m.tau.push_back(r.tau[i]);
      continue;
    }
    m.time.append(r.time(i, 0) + f * (r.time(i + 1, 0) - r.time(i, 0)));
    VecX q = (1 - f) * r.q[i] + f * r.q[i + 1];
    const Eigen::Quaterniond Q0 = baseQuat(r.q[i]).normalized(), Q1 = baseQuat(r.q[i + 1]).normalized();
    Eigen::Quaterniond Q = Q0.slerp(f, Q1).normalized();
    if (Q.dot(Q0) < 0) Q.coeffs() *= -1.0;  // the hemisphere of the sample before
    q.segment<4>(3) << Q.w(), Q.x(), Q.y(), Q.z();
    m.q.push_back(q);
    const Mat3 Rt = Q.toRotationMatrix().transpose();
    for (auto [src, dst] : {std::pair<const Table*, Table*>{&r.v, &m.v}, {&r.a, &m.a}, {&r.tau, &m.tau}}) {
      VecX x = (1 - f) * worldAligned(*src, i, Q0) + f * worldAligned(*src, i + 1, Q1);
      x.head<3>() = Rt * x.head<3>();
      x.segment<3>(3) = Rt * x.segment<3>(3);
      dst->push_back(x);
    }
  }
  return m;
}

void cutToClip(ExportMotion& m) {
  const double from = m.clip_start - 1e-6, to = m.usable_until + 1e-6;
  ExportMotion c = m;
  for (Table* t : {&c.time, &c.q, &c.v, &c.a, &c.tau}) t->data.clear();
  for (int k = 0; k < m.frames(); ++k) {
    if (m.time(k, 0) < from || m.time(k, 0) > to) continue;
    c.time.append(m.time(k, 0));
    c.q.push_back(m.q[k]);
    c.v.push_back(m.v[k]);
    c.a.push_back(m.a[k]);
    c.tau.push_back(m.tau[k]);
  }
  if (c.frames() == 0)
    throw std::invalid_argument("no row between clip_start " + std::to_string(m.clip_start) + " s and usable_until " +
                                std::to_string(m.usable_until) +
                                " s (an output that lost balance and ends moving is usable nowhere)");
  c.clip_only = true;
  m = std::move(c);
}

}  // namespace mrac::formats
