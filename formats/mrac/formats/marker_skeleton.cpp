#include "mrac/formats/marker_skeleton.hpp"

#include <array>
#include <cctype>
#include <cmath>

namespace mrac::formats {

namespace {

// Marker roles, the labels that fill them (after the subject prefix "Name:", any case), required or not.
enum Role {
  LASI,
  RASI,
  LPSI,
  RPSI,
  LKNE,
  RKNE,
  LANK,
  RANK,
  LHEE,
  RHEE,
  LTOE,
  RTOE,
  LSHO,
  RSHO,
  LELB,
  RELB,
  LWRA,
  LWRB,
  RWRA,
  RWRB,
  LFIN,
  RFIN,
  LFHD,
  RFHD,
  LBHD,
  RBHD,
  C7,
  T10,
  CLAV,
  STRN,
  kRoles
};
struct RoleSpec {
  const char* role;
  const char* aliases[2];  // nullptr-terminated
  bool required;
};
const RoleSpec kRoleSpecs[kRoles] = {
    {"LASI", {"LFWT", nullptr}, true}, {"RASI", {"RFWT", nullptr}, true}, {"LPSI", {"LBWT", nullptr}, true},
    {"RPSI", {"RBWT", nullptr}, true}, {"LKNE", {nullptr}, true},         {"RKNE", {nullptr}, true},
    {"LANK", {nullptr}, true},         {"RANK", {nullptr}, true},         {"LHEE", {nullptr}, false},
    {"RHEE", {nullptr}, false},        {"LTOE", {nullptr}, false},        {"RTOE", {nullptr}, false},
    {"LSHO", {nullptr}, true},         {"RSHO", {nullptr}, true},         {"LELB", {nullptr}, true},
    {"RELB", {nullptr}, true},         {"LWRA", {nullptr}, true},         {"LWRB", {nullptr}, true},
    {"RWRA", {nullptr}, true},         {"RWRB", {nullptr}, true},         {"LFIN", {nullptr}, false},
    {"RFIN", {nullptr}, false},        {"LFHD", {nullptr}, true},         {"RFHD", {nullptr}, true},
    {"LBHD", {nullptr}, true},         {"RBHD", {nullptr}, true},         {"C7", {nullptr}, true},
    {"T10", {nullptr}, true},          {"CLAV", {nullptr}, true},         {"STRN", {nullptr}, true},
};

// Joints, parent before child.
enum Joint {
  Pelvis,
  RHip,
  RKnee,
  RAnkle,
  RToe,
  LHip,
  LKnee,
  LAnkle,
  LToe,
  Chest,
  Head,
  RShoulder,
  RElbow,
  RHand,
  LShoulder,
  LElbow,
  LHand,
  kJoints
};
const char* const kJointNames[kJoints] = {"pelvis",  "r_hip",   "r_knee",     "r_ankle", "r_toe", "l_hip",
                                          "l_knee",  "l_ankle", "l_toe",      "chest",   "head",  "r_shoulder",
                                          "r_elbow", "r_hand",  "l_shoulder", "l_elbow", "l_hand"};
const int kParent[kJoints] = {-1,     Pelvis, RHip,  RKnee,     RAnkle, Pelvis, LHip,      LKnee, LAnkle,
                              Pelvis, Chest,  Chest, RShoulder, RElbow, Chest,  LShoulder, LElbow};

std::string bareUpper(const std::string& label) {
  std::string s = label.substr(label.find_last_of(':') == std::string::npos ? 0 : label.find_last_of(':') + 1);
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

/// unit(v), false when |v| is too small to give a direction.
bool unit(const Vec3& v, Vec3& out) {
  const double n = v.norm();
  if (!(n > 1e-9) || !std::isfinite(n)) return false;
  out = v / n;
  return true;
}

/// The rotation with x along `x` and y along `y` orthogonalised against it; false when degenerate.
bool frame(const Vec3& x, const Vec3& y, Mat3& R) {
  Vec3 ux, uy;
  if (!unit(x, ux) || !unit(y - y.dot(ux) * ux, uy)) return false;
  R.col(0) = ux;
  R.col(1) = uy;
  R.col(2) = ux.cross(uy);
  return true;
}

/// `v` without its component along the unit `axis`, as a unit vector (false when parallel).
bool across(const Vec3& v, const Vec3& axis, Vec3& out) { return unit(v - v.dot(axis) * axis, out); }

struct Centres {
  std::array<Vec3, kJoints> p;
  std::array<Mat3, kJoints> R;
};

class Builder {
 public:
  Builder(const C3dMarkers& c, const MarkerSkeletonOptions& o) : c_(c), o_(o) {
    r_ = o.marker_diameter / 2;
    if (const C3dParameter* d = c.parameter("SEG", "MARKER_DIAMETER");
        d && !d->numbers.empty() && std::isfinite(d->numbers[0]) && d->numbers[0] > 0 && d->numbers[0] < 100)
      r_ = d->numbers[0] * c.metres_per_unit / 2;
  }

  void resolve(MarkerSkeletonInfo* info) {
    std::string missing;
    for (int k = 0; k < kRoles; ++k) {
      const RoleSpec& s = kRoleSpecs[k];
      idx_[k] = -1;
      std::string wanted;
      for (const auto& [role, label] : o_.markers)
        if (bareUpper(role) == s.role) wanted = label;
      for (int m = 0; m < c_.num_markers && idx_[k] < 0; ++m) {
        const std::string& l = c_.labels[static_cast<size_t>(m)];
        if (!wanted.empty()) {
          if (l == wanted || bareUpper(l) == bareUpper(wanted)) idx_[k] = m;
          continue;
        }
        const std::string b = bareUpper(l);
        if (b == s.role) idx_[k] = m;
        for (const char* a : s.aliases)
          if (a && b == a) idx_[k] = m;
      }
      if (idx_[k] < 0 && s.required) {
        missing += std::string(missing.empty() ? "" : ", ") + s.role;
        if (!wanted.empty())
          missing += " (given as " + wanted + ")";
        else if (s.aliases[0])
          missing += std::string(" (or ") + s.aliases[0] + ")";
      }
      if (idx_[k] >= 0 && info) info->used.emplace_back(s.role, c_.labels[static_cast<size_t>(idx_[k])]);
    }
    if (!missing.empty()) {
      std::string have;
      for (int m = 0; m < c_.num_markers && m < 60; ++m)
        have += std::string(m ? " " : "") + c_.labels[static_cast<size_t>(m)];
      throw MocapError(
          c_.source, 0,
          "no marker for " + missing +
              ": joint centres need the plug-in-gait-like marker set of docs/mocap.md (labels in the file: " + have +
              (c_.num_markers > 60 ? " ..." : "") + "); map a label to a role with the markers option");
    }
  }

  /// The joint centres and segment frames of `f`; false when a marker they need is missing.
  bool centres(int f, Centres& out) const {
    for (int k = 0; k < kRoles; ++k)
      if (kRoleSpecs[k].required && !c_.valid(f, idx_[k])) return false;
    auto at = [&](Role k) { return c_.position(f, idx_[k]); };
    auto has = [&](Role k) { return idx_[k] >= 0 && c_.valid(f, idx_[k]); };

    // Pelvis (x forward, y left, z up) and the hip centres (Bell et al. 1990: 19% posterior, 30%
    // inferior, 36% lateral of the inter-ASIS distance, from the ASIS midpoint).
    const Vec3 O = (at(LASI) + at(RASI)) / 2, S = (at(LPSI) + at(RPSI)) / 2;
    Mat3 P;  // y exactly left (the ASIS line), x forward
    Vec3 left, fwd;
    if (!unit(at(LASI) - at(RASI), left) || !across(O - S, left, fwd)) return false;
    P.col(0) = fwd;
    P.col(1) = left;
    P.col(2) = fwd.cross(left);
    const double W = (at(LASI) - at(RASI)).norm();
    const Vec3 hip_r = O + P * Vec3(-0.19 * W, -0.36 * W, -0.30 * W);
    const Vec3 hip_l = O + P * Vec3(-0.19 * W, 0.36 * W, -0.30 * W);
    out.p[Pelvis] = (hip_r + hip_l) / 2;
    out.p[RHip] = hip_r;
    out.p[LHip] = hip_l;
    for (int j : {Pelvis, RHip, RKnee, RAnkle, RToe, LHip, LKnee, LAnkle, LToe}) out.R[static_cast<size_t>(j)] = P;

    // Knees and ankles: the lateral marker moved medially by half the joint width plus the marker radius.
    struct Leg {
      Role kne, ank, hee, toe;
      Joint hip, knee, ankle, toe_j;
      double medial_sign;  // medial = sign × pelvis left
    };
    const Leg legs[2] = {{RKNE, RANK, RHEE, RTOE, RHip, RKnee, RAnkle, RToe, 1.0},
                         {LKNE, LANK, LHEE, LTOE, LHip, LKnee, LAnkle, LToe, -1.0}};
    for (const Leg& g : legs) {
      const Vec3 medial = g.medial_sign * left;
      Vec3 thigh, m;
      if (!unit(at(g.kne) - out.p[g.hip], thigh) || !across(medial, thigh, m)) return false;
      out.p[g.knee] = at(g.kne) + (o_.knee_width / 2 + r_) * m;
      Vec3 shank;
      if (!unit(at(g.ank) - out.p[g.knee], shank)) return false;
      Vec3 ma;
      bool foot_axis = false;
      if (has(g.hee) && has(g.toe)) {
        // The ankle axis: across the shank and the foot (heel → toe), pointing medially.
        foot_axis = unit(shank.cross(at(g.toe) - at(g.hee)), ma);
        if (foot_axis && ma.dot(medial) < 0) ma = -ma;
      }
      if (!foot_axis && !across(medial, shank, ma)) return false;
      out.p[g.ankle] = at(g.ank) + (o_.ankle_width / 2 + r_) * ma;
      out.p[g.toe_j] = has(g.toe) ? at(g.toe) : out.p[g.ankle] + 0.12 * fwd;
    }

    // Thorax (x forward, z up) from C7, T10, CLAV, STRN; the shoulders below the acromion markers.
    const Vec3 top = (at(C7) + at(CLAV)) / 2, bottom = (at(T10) + at(STRN)) / 2;
    const Vec3 front = (at(CLAV) + at(STRN)) / 2, back = (at(C7) + at(T10)) / 2;
    Vec3 up, tf;
    if (!unit(top - bottom, up) || !across(front - back, up, tf)) return false;
    Mat3 T;
    T.col(0) = tf;
    T.col(1) = up.cross(tf);
    T.col(2) = up;
    out.p[Chest] = (top + bottom) / 2;
    for (int j : {Chest, RShoulder, RElbow, LShoulder, LElbow}) out.R[static_cast<size_t>(j)] = T;
    out.p[RShoulder] = at(RSHO) - o_.shoulder_offset * up;
    out.p[LShoulder] = at(LSHO) - o_.shoulder_offset * up;

    // Head: the centre of the four head markers, x forward, y left.
    const Vec3 hf = (at(LFHD) + at(RFHD)) / 2, hb = (at(LBHD) + at(RBHD)) / 2;
    out.p[Head] = (hf + hb) / 2;
    if (!frame(hf - hb, (at(LFHD) + at(LBHD)) / 2 - (at(RFHD) + at(RBHD)) / 2, out.R[Head])) return false;

    // Elbows (the lateral marker moved towards the shoulder–wrist line), wrists (between the two
    // wrist markers) and hands (x towards the finger marker, else along the forearm; y radial).
    struct Arm {
      Role elb, wra, wrb, fin;
      Joint shoulder, elbow, hand;
    };
    const Arm arms[2] = {{RELB, RWRA, RWRB, RFIN, RShoulder, RElbow, RHand},
                         {LELB, LWRA, LWRB, LFIN, LShoulder, LElbow, LHand}};
    for (const Arm& a : arms) {
      const Vec3 wrist = (at(a.wra) + at(a.wrb)) / 2, E = at(a.elb), Sh = out.p[a.shoulder];
      Vec3 line, towards;
      out.p[a.elbow] = E;
      if (unit(wrist - Sh, line) && unit(Sh + (E - Sh).dot(line) * line - E, towards))
        out.p[a.elbow] = E + (o_.elbow_width / 2 + r_) * towards;
      out.p[a.hand] = wrist;
      const Vec3 along = has(a.fin) ? Vec3(at(a.fin) - wrist) : Vec3(wrist - out.p[a.elbow]);
      if (!frame(along, at(a.wra) - at(a.wrb), out.R[a.hand])) return false;
    }
    return true;
  }

 private:
  const C3dMarkers& c_;
  const MarkerSkeletonOptions& o_;
  double r_ = 0.007;
  std::array<int, kRoles> idx_{};
};

}  // namespace

SkeletonMotion markerSkeleton(const C3dMarkers& c, const MarkerSkeletonOptions& options, MarkerSkeletonInfo* info) {
  Builder b(c, options);
  if (info) *info = {};
  b.resolve(info);

  SkeletonMotion m;
  m.source = c.source;
  m.rate = c.rate;
  m.units.metres_per_unit = c.metres_per_unit;
  m.units.length_unit = c.units;
  m.units.length_origin = "declared";
  m.units.up = UpAxis::Z;  // C3D labs are Z up; POINT:Y_SCREEN "+Y" says Y
  if (const C3dParameter* ys = c.parameter("POINT", "Y_SCREEN"); ys && !ys->strings.empty()) {
    const std::string& s = ys->strings[0];
    if (!s.empty() && (s.back() == 'Y' || s.back() == 'y')) m.units.up = UpAxis::Y;
  }
  m.joints.resize(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    m.joints[static_cast<size_t>(j)].name = kJointNames[j];
    m.joints[static_cast<size_t>(j)].parent = kParent[j];
    m.joints[static_cast<size_t>(j)].track = j;
  }
  m.num_tracks = kJoints;
  m.num_frames = c.num_frames;
  m.rotations.resize(static_cast<size_t>(c.num_frames) * kJoints);
  m.translations.resize(static_cast<size_t>(c.num_frames) * kJoints);

  Centres x;
  int held = 0, first_good = -1, last_good = -1;
  for (int f = 0; f < c.num_frames; ++f) {
    if (!b.centres(f, x)) {
      ++held;
      if (last_good >= 0)
        for (int j = 0; j < kJoints; ++j) {
          m.rotation(f, j) = m.rotation(last_good, j);
          m.translations[static_cast<size_t>(f) * kJoints + j] =
              m.translations[static_cast<size_t>(last_good) * kJoints + j];
        }
      continue;
    }
    for (int j = 0; j < kJoints; ++j) {
      const int p = kParent[j];
      const Mat3 Rp = p < 0 ? Mat3::Identity() : x.R[static_cast<size_t>(p)];
      const Vec3 pp = p < 0 ? Vec3::Zero() : x.p[static_cast<size_t>(p)];
      m.rotation(f, j) = Eigen::Quaterniond(Rp.transpose() * x.R[static_cast<size_t>(j)]).normalized();
      m.translations[static_cast<size_t>(f) * kJoints + j] = Rp.transpose() * (x.p[static_cast<size_t>(j)] - pp);
    }
    if (first_good < 0) {
      // Leading incomplete frames take the first complete one.
      for (int g = 0; g < f; ++g)
        for (int j = 0; j < kJoints; ++j) {
          m.rotation(g, j) = m.rotation(f, j);
          m.translations[static_cast<size_t>(g) * kJoints + j] = m.translations[static_cast<size_t>(f) * kJoints + j];
        }
      first_good = f;
    }
    last_good = f;
  }
  if (first_good < 0)
    throw MocapError(c.source, 0,
                     "no frame has every marker the joint centres need (all " + std::to_string(c.num_frames) +
                         " frames miss one, or their markers are degenerate)");
  for (int j = 0; j < kJoints; ++j)
    m.joints[static_cast<size_t>(j)].offset = m.translations[static_cast<size_t>(first_good) * kJoints + j];
  if (info) info->held_frames = held;
  return m;
}

}  // namespace mrac::formats
