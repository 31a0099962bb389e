// Spatial algebra in Featherstone's convention (docs/notation.md).
//
//   motion vector  v = [ω; v]   (angular first), force vector f = [n; f] (moment first)
//   BXA            maps motion vectors from frame A to frame B:  [E 0; -E·S(r) E]
//                  with E = B_R_A and r = position of B's origin relative to A, in A coordinates
//   forces         transform with BXA⁻ᵀ (written X* below)
//
// A `Transform` stores (E, r) instead of the 6x6 matrix; the products below are the 6x6 products
// written out. The ones in RNEA's inner loop (apply, applyTransposeForce, crossForce, Inertia · v)
// are written per component: Eigen's partly vectorised 3-vector code shuffles and spills, and the
// scalar form is ~20% faster there (docs/performance.md). A `Pose` is the placement of a frame in another frame
// (Drake's X_WB: R_WB, p_WB).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mrac {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Mat3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;

/// S(p): the skew matrix with S(p) w = p × w.
inline Mat3 skew(const Vec3& p) {
  Mat3 s;
  s << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return s;
}

/// Placement of frame B in frame A: p_A = R * p_B + p.
struct Pose {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();

  Pose() = default;
  Pose(const Mat3& R_, const Vec3& p_) : R(R_), p(p_) {}
  static Pose Identity() { return Pose(); }

  Pose operator*(const Pose& o) const { return Pose(R * o.R, R * o.p + p); }
  Pose inverse() const { return Pose(R.transpose(), -(R.transpose() * p)); }
  Vec3 act(const Vec3& x) const { return R * x + p; }
};

/// Spatial transform BXA stored as (E = B_R_A, r = A_p_B).
struct Transform {
  Mat3 E = Mat3::Identity();
  Vec3 r = Vec3::Zero();

  Transform() = default;
  Transform(const Mat3& E_, const Vec3& r_) : E(E_), r(r_) {}

  /// The transform from the parent frame A to a frame B placed at `X_AB` in A.
  static Transform fromPose(const Pose& X_AB) { return Transform(X_AB.R.transpose(), X_AB.p); }
  /// The placement of B in A.
  Pose toPose() const { return Pose(E.transpose(), r); }

  /// BXA · v (motion A → B): [E ω; E (v − r × ω)].
  Vec6 apply(const Vec6& v) const {
    const double w0 = v[0], w1 = v[1], w2 = v[2];
    const double u0 = v[3] - (r[1] * w2 - r[2] * w1);
    const double u1 = v[4] - (r[2] * w0 - r[0] * w2);
    const double u2 = v[5] - (r[0] * w1 - r[1] * w0);
    Vec6 out;
    out[0] = E(0, 0) * w0 + E(0, 1) * w1 + E(0, 2) * w2;
    out[1] = E(1, 0) * w0 + E(1, 1) * w1 + E(1, 2) * w2;
    out[2] = E(2, 0) * w0 + E(2, 1) * w1 + E(2, 2) * w2;
    out[3] = E(0, 0) * u0 + E(0, 1) * u1 + E(0, 2) * u2;
    out[4] = E(1, 0) * u0 + E(1, 1) * u1 + E(1, 2) * u2;
    out[5] = E(2, 0) * u0 + E(2, 1) * u1 + E(2, 2) * u2;
    return out;
  }
  /// BXA⁻ᵀ · f (force A → B).
  Vec6 applyForce(const Vec6& f) const {
    Vec6 out;
    const Vec3 fl = f.tail<3>();
    out.head<3>() = E * (f.head<3>() - r.cross(fl));
    out.tail<3>() = E * fl;
    return out;
  }
  /// BXA⁻¹ · v (motion B → A).
  Vec6 applyInverse(const Vec6& v) const {
    Vec6 out;
    const Vec3 w = E.transpose() * v.head<3>();
    out.head<3>() = w;
    out.tail<3>() = E.transpose() * v.tail<3>() + r.cross(w);
    return out;
  }
  /// BXAᵀ · f (force B → A): [Eᵀ n + r × Eᵀ f; Eᵀ f].
  Vec6 applyTransposeForce(const Vec6& f) const {
    const double n0 = f[0], n1 = f[1], n2 = f[2], f0 = f[3], f1 = f[4], f2 = f[5];
    const double g0 = E(0, 0) * f0 + E(1, 0) * f1 + E(2, 0) * f2;
    const double g1 = E(0, 1) * f0 + E(1, 1) * f1 + E(2, 1) * f2;
    const double g2 = E(0, 2) * f0 + E(1, 2) * f1 + E(2, 2) * f2;
    Vec6 out;
    out[0] = E(0, 0) * n0 + E(1, 0) * n1 + E(2, 0) * n2 + (r[1] * g2 - r[2] * g1);
    out[1] = E(0, 1) * n0 + E(1, 1) * n1 + E(2, 1) * n2 + (r[2] * g0 - r[0] * g2);
    out[2] = E(0, 2) * n0 + E(1, 2) * n1 + E(2, 2) * n2 + (r[0] * g1 - r[1] * g0);
    out[3] = g0;
    out[4] = g1;
    out[5] = g2;
    return out;
  }
  /// (BXA) (AXC) = BXC.
  Transform operator*(const Transform& o) const { return Transform(E * o.E, o.r + o.E.transpose() * r); }
  Transform inverse() const { return Transform(E.transpose(), -(E * r)); }

  /// The 6x6 motion-transform matrix.
  Mat6 matrix() const {
    Mat6 X;
    X.topLeftCorner<3, 3>() = E;
    X.topRightCorner<3, 3>().setZero();
    X.bottomLeftCorner<3, 3>() = -E * skew(r);
    X.bottomRightCorner<3, 3>() = E;
    return X;
  }
};

/// v ×  m (motion cross product).
inline Vec6 crossMotion(const Vec6& v, const Vec6& m) {
  Vec6 out;
  const Vec3 w = v.head<3>(), vl = v.tail<3>();
  out.head<3>() = w.cross(m.head<3>());
  out.tail<3>() = w.cross(m.tail<3>()) + vl.cross(m.head<3>());
  return out;
}
/// v ×* f (force cross product): [ω × n + v × f; ω × f].
inline Vec6 crossForce(const Vec6& v, const Vec6& f) {
  const double w0 = v[0], w1 = v[1], w2 = v[2], v0 = v[3], v1 = v[4], v2 = v[5];
  const double n0 = f[0], n1 = f[1], n2 = f[2], f0 = f[3], f1 = f[4], f2 = f[5];
  Vec6 out;
  out[0] = (w1 * n2 - w2 * n1) + (v1 * f2 - v2 * f1);
  out[1] = (w2 * n0 - w0 * n2) + (v2 * f0 - v0 * f2);
  out[2] = (w0 * n1 - w1 * n0) + (v0 * f1 - v1 * f0);
  out[3] = w1 * f2 - w2 * f1;
  out[4] = w2 * f0 - w0 * f2;
  out[5] = w0 * f1 - w1 * f0;
  return out;
}

/// Rigid-body inertia about a frame's origin, in that frame:
/// mass m, first moment h = m c, rotational inertia Io about the origin.
struct Inertia {
  double m = 0.0;
  Vec3 h = Vec3::Zero();
  Mat3 Io = Mat3::Zero();

  Inertia() = default;
  /// From mass, centre of mass c and rotational inertia Ic about the centre of mass.
  static Inertia fromMassComInertia(double m, const Vec3& c, const Mat3& Ic) {
    Inertia I;
    I.m = m;
    I.h = m * c;
    I.Io = Ic + m * (skew(c) * skew(c).transpose());
    return I;
  }
  Vec3 com() const { return m > 0 ? Vec3(h / m) : Vec3::Zero(); }
  Mat3 inertiaAboutCom() const { return m > 0 ? Mat3(Io - skew(h) * skew(h).transpose() / m) : Io; }

  /// I · v (momentum of a body moving with v): [Io ω + h × v; m v − h × ω].
  Vec6 operator*(const Vec6& v) const {
    const double w0 = v[0], w1 = v[1], w2 = v[2], v0 = v[3], v1 = v[4], v2 = v[5];
    Vec6 out;
    out[0] = Io(0, 0) * w0 + Io(0, 1) * w1 + Io(0, 2) * w2 + (h[1] * v2 - h[2] * v1);
    out[1] = Io(1, 0) * w0 + Io(1, 1) * w1 + Io(1, 2) * w2 + (h[2] * v0 - h[0] * v2);
    out[2] = Io(2, 0) * w0 + Io(2, 1) * w1 + Io(2, 2) * w2 + (h[0] * v1 - h[1] * v0);
    out[3] = m * v0 - (h[1] * w2 - h[2] * w1);
    out[4] = m * v1 - (h[2] * w0 - h[0] * w2);
    out[5] = m * v2 - (h[0] * w1 - h[1] * w0);
    return out;
  }
  Inertia operator+(const Inertia& o) const {
    Inertia s;
    s.m = m + o.m;
    s.h = h + o.h;
    s.Io = Io + o.Io;
    return s;
  }
  /// The same inertia expressed in frame A, given the placement X_AB of this body's frame B in A.
  Inertia expressedIn(const Pose& X_AB) const {
    Inertia out;
    out.m = m;
    const Vec3 c_A = X_AB.R * com() + X_AB.p;
    out.h = m * c_A;
    out.Io = X_AB.R * inertiaAboutCom() * X_AB.R.transpose() + m * (skew(c_A) * skew(c_A).transpose());
    return out;
  }
  Mat6 matrix() const {
    Mat6 M;
    M.topLeftCorner<3, 3>() = Io;
    M.topRightCorner<3, 3>() = skew(h);
    M.bottomLeftCorner<3, 3>() = skew(h).transpose();
    M.bottomRightCorner<3, 3>() = m * Mat3::Identity();
    return M;
  }
};

/// Rotation matrix from a unit quaternion given as (w, x, y, z).
Mat3 quatToRot(double w, double x, double y, double z);
/// Rotation matrix from URDF roll-pitch-yaw (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)).
Mat3 rpyToRot(const Vec3& rpy);
/// Exponential of a body twist [ω; v] (the screw motion of duration 1), as a pose.
Pose exp6(const Vec6& twist);
/// Logarithm of a pose as the body twist that reaches it in unit time.
Vec6 log6(const Pose& X);
Vec3 log3Large(const Mat3& R, const Vec3& s, double c);  // log3 beyond small angles (spatial.cpp)

/// Rotation vector (axis * angle) of a rotation matrix. From R = cos θ I + sin θ [a]× + (1 − cos θ) a aᵀ:
/// the antisymmetric part gives s = 2 sin θ a, the trace 1 + 2 cos θ. Small angles (most calls: the
/// landmark smoothing's neighbouring frames, IK errors) inline: θ / sin θ = asin(x) / x with x = sin θ,
/// its series to x¹⁴ in x² = |s|²/4 (no square root, no atan2; the next term is under 2e-18 at x = 0.1);
/// larger angles take θ = atan2(sin θ, cos θ), and near π the axis from the symmetric part. The tests
/// compare it with Eigen::AngleAxisd (which goes through a quaternion and was a tenth of the IK's time).
inline Vec3 log3(const Mat3& R) {
  const Vec3 s(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double c = 0.5 * (R(0, 0) + R(1, 1) + R(2, 2) - 1.0);
  const double x2 = 0.25 * s.squaredNorm();
  if (!(c > 0 && x2 < 0.01)) return log3Large(R, s, std::min(std::max(c, -1.0), 1.0));
  // Estrin's scheme: the coefficients (2n)! / (4ⁿ (n!)² (2n + 1)) in pairs.
  const double x4 = x2 * x2, x8 = x4 * x4;
  const double p01 = 1.0 + x2 * (1.0 / 6), p23 = 3.0 / 40 + x2 * (5.0 / 112);
  const double p45 = 35.0 / 1152 + x2 * (63.0 / 2816), p67 = 231.0 / 13312 + x2 * (143.0 / 10240);
  const double k = (p01 + x4 * p23) + x8 * (p45 + x4 * p67);
  return (0.5 * k) * s;
}
/// Rotation matrix of a rotation vector.
Mat3 exp3(const Vec3& w);

}  // namespace mrac
