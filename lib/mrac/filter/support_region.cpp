#include "mrac/filter/support_region.hpp"

#include <algorithm>
#include <cmath>

namespace mrac {

namespace {
double cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}
Vec2 closestOnSegment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0) return a;
  const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return a + t * ab;
}
}  // namespace

ConvexPolygon ConvexPolygon::hull(const Vec2* pts, int n) {
  // Andrew's monotone chain on a fixed-size copy, coordinates snapped to a 1e-9 m grid first: points
  // on one line parallel to an axis (the heels of two feet side by side) then have bitwise-equal
  // coordinates, so the sort visits them in order along the line. Without it, roundoff of 1e-17 in x
  // sorted a heel corner before a point between it and the other heel, the near-zero turn was taken
  // as collinear and the corner dropped: the support lost a quarter of its area.
  std::array<Vec2, 2 * kMaxVertices> p;
  n = std::min(n, 2 * kMaxVertices);
  constexpr double kGrid = 1e-9;  // m
  for (int i = 0; i < n; ++i)
    p[i] = Vec2(std::round(pts[i].x() / kGrid) * kGrid, std::round(pts[i].y() / kGrid) * kGrid);
  std::sort(p.begin(), p.begin() + n,
            [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::array<Vec2, 4 * kMaxVertices> h;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 1e-15) --k;
    h[k++] = p[i];
  }
  for (int i = n - 2, t = k + 1; i >= 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 1e-15) --k;
    h[k++] = p[i];
  }
  ConvexPolygon out;
  out.n_ = std::min(std::max(k - 1, n > 0 ? 1 : 0), kMaxVertices);
  for (int i = 0; i < out.n_; ++i) out.v_[i] = h[i];
  return out;
}

double ConvexPolygon::area() const {
  double a = 0;
  for (int i = 0; i < n_; ++i) {
    const Vec2& p = v_[i];
    const Vec2& q = v_[(i + 1) % n_];
    a += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * a;
}

Vec2 ConvexPolygon::centroid() const {
  if (n_ < 3) {
    Vec2 c = Vec2::Zero();
    for (int i = 0; i < n_; ++i) c += v_[i];
    return n_ ? Vec2(c / n_) : c;
  }
  Vec2 c = Vec2::Zero();
  double a = 0;
  for (int i = 0; i < n_; ++i) {
    const Vec2& p = v_[i];
    const Vec2& q = v_[(i + 1) % n_];
    const double w = p.x() * q.y() - p.y() * q.x();
    a += w;
    c += w * (p + q);
  }
  return c / (3.0 * a);
}

double ConvexPolygon::minimumWidth() const {
  if (n_ < 3) return 0.0;
  // For a convex polygon the narrowest strip has one side on an edge (rotating calipers).
  double w = INFINITY;
  for (int i = 0; i < n_; ++i) {
    const Vec2 a = v_[i], e = v_[(i + 1) % n_] - a;
    const double len = e.norm();
    if (len <= 0) continue;
    double far = 0;
    for (int k = 0; k < n_; ++k)
      far = std::max(far, std::abs(e.x() * (v_[k].y() - a.y()) - e.y() * (v_[k].x() - a.x())) / len);
    w = std::min(w, far);
  }
  return w;
}

ConvexPolygon ConvexPolygon::shrunk(double margin) const {
  if (n_ < 3 || margin <= 0) return *this;
  // Each edge i: points x with nᵢ·x <= dᵢ (outward normal nᵢ); move in: dᵢ − margin. Vertex i of the
  // result is the intersection of the shifted edges i−1 and i. Edges that vanish are removed by
  // taking the hull of the intersections that satisfy every shifted half-plane.
  std::array<Vec2, kMaxVertices> nrm;
  std::array<double, kMaxVertices> d;
  for (int i = 0; i < n_; ++i) {
    const Vec2 e = v_[(i + 1) % n_] - v_[i];
    nrm[i] = Vec2(e.y(), -e.x()).normalized();
    d[i] = nrm[i].dot(v_[i]) - margin;
  }
  std::array<Vec2, kMaxVertices * kMaxVertices / 4> cand;
  int nc = 0;
  for (int i = 0; i < n_; ++i)
    for (int j = i + 1; j < n_; ++j) {
      const double det = nrm[i].x() * nrm[j].y() - nrm[i].y() * nrm[j].x();
      if (std::abs(det) < 1e-12) continue;
      const Vec2 x((d[i] * nrm[j].y() - nrm[i].y() * d[j]) / det, (nrm[i].x() * d[j] - d[i] * nrm[j].x()) / det);
      bool ok = true;
      for (int k = 0; k < n_ && ok; ++k) ok = nrm[k].dot(x) <= d[k] + 1e-12;
      if (ok && nc < static_cast<int>(cand.size())) cand[nc++] = x;
    }
  if (nc == 0) {
    ConvexPolygon c;
    c.n_ = 1;
    c.v_[0] = centroid();
    return c;
  }
  return hull(cand.data(), nc);
}

double ConvexPolygon::signedDistance(const Vec2& p) const {
  if (n_ == 0) return INFINITY;
  if (n_ == 1) return (p - v_[0]).norm();
  double best = INFINITY;
  bool inside = n_ >= 3;
  for (int i = 0; i < n_; ++i) {
    const Vec2& a = v_[i];
    const Vec2& b = v_[(i + 1) % n_];
    best = std::min(best, (p - closestOnSegment(p, a, b)).norm());
    if (cross(a, b, p) < 0) inside = false;
  }
  return inside ? -best : best;
}

Vec2 ConvexPolygon::project(const Vec2& p) const {
  if (n_ == 0) return p;
  if (n_ == 1) return v_[0];
  if (signedDistance(p) <= 0) return p;
  Vec2 best = v_[0];
  double bd = INFINITY;
  for (int i = 0; i < n_; ++i) {
    const Vec2 c = closestOnSegment(p, v_[i], v_[(i + 1) % n_]);
    const double dd = (p - c).squaredNorm();
    if (dd < bd) {
      bd = dd;
      best = c;
    }
  }
  return best;
}

}  // namespace mrac
