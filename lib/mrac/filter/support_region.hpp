// Support region on the ground (method.md §3): convex hull of the sole polygons of the feet in
// contact (world x-y, on the ground plane of the soles), shrunk inwards by a safety margin; inside test, signed
// distance, projection. Fixed capacity (no allocation after construction): up to kMaxVertices hull vertices.
#pragma once

#include <array>

#include "mrac/spatial.hpp"

namespace mrac {

using Vec2 = Eigen::Vector2d;

class ConvexPolygon {
 public:
  static constexpr int kMaxVertices = 32;

  ConvexPolygon() = default;
  /// Convex hull of the points (counter-clockwise, collinear points dropped).
  static ConvexPolygon hull(const Vec2* pts, int n);

  int size() const { return n_; }
  const Vec2& vertex(int i) const { return v_[i]; }
  double area() const;

  /// The polygon shrunk inwards by `margin` (edges moved in, intersected). If the margin consumes the
  /// polygon it collapses to its centroid (size 1).
  ConvexPolygon shrunk(double margin) const;

  /// Signed distance: negative inside (minus the distance to the boundary), positive outside.
  double signedDistance(const Vec2& p) const;
  bool contains(const Vec2& p, double tol = 1e-12) const { return signedDistance(p) <= tol; }
  /// Closest point of the polygon (the point itself when inside).
  Vec2 project(const Vec2& p) const;
  Vec2 centroid() const;
  /// The smallest width (the least distance between two parallel supporting lines; 0 below 3
  /// vertices): a margin of half of it or more makes shrunk() collapse.
  double minimumWidth() const;

 private:
  std::array<Vec2, kMaxVertices> v_;
  int n_ = 0;
};

}  // namespace mrac
