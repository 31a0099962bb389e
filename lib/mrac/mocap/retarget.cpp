#include "mrac/mocap/retarget.hpp"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>

#include "mrac/data.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/mocap/skeleton_kinematics.hpp"
#include "mrac/nearest_name.hpp"

namespace mrac {

namespace {

constexpr int idx(Landmark l) { return static_cast<int>(l); }
constexpr Landmark kShoulder[2] = {Landmark::RShoulder, Landmark::LShoulder};
constexpr Landmark kElbow[2] = {Landmark::RElbow, Landmark::LElbow};
constexpr Landmark kHand[2] = {Landmark::RHand, Landmark::LHand};
constexpr Landmark kHip[2] = {Landmark::RHip, Landmark::LHip};
constexpr Landmark kKnee[2] = {Landmark::RKnee, Landmark::LKnee};
constexpr Landmark kAnkle[2] = {Landmark::RAnkle, Landmark::LAnkle};

bool iequal(const char* a, size_t n, const char* b, size_t m) {
  if (n != m) return false;
  for (size_t k = 0; k < n; ++k)
    if (std::tolower(static_cast<unsigned char>(a[k])) != std::tolower(static_cast<unsigned char>(b[k]))) return false;
  return true;
}

/// The skeleton's joint with the name `name` (jointHasName): an exact match first, then the first
/// other joint (end sites excluded) that has it.
int findJoint(const SkeletonMotion& m, const std::string& name) {
  const int exact = m.jointIndex(name);
  if (exact >= 0) return exact;
  for (int j = 0; j < m.jointCount(); ++j)
    if (!m.joints[static_cast<size_t>(j)].end_site && jointHasName(m.joints[static_cast<size_t>(j)].name, name))
      return j;
  return -1;
}

int landmarkIndex(const std::string& name) {
  for (int l = 0; l < kLandmarkCount; ++l)
    if (name == landmarkName(static_cast<Landmark>(l))) return l;
  return -1;
}

std::string landmarkList() {
  std::string s;
  for (int l = 0; l < kLandmarkCount; ++l) s += std::string(l ? ", " : "") + landmarkName(static_cast<Landmark>(l));
  return s;
}

/// "'torso' is not a landmark (did you mean ...? the landmarks: ...)".
std::string notALandmark(const std::string& name) {
  std::vector<std::string> known;
  for (int l = 0; l < kLandmarkCount; ++l) known.emplace_back(landmarkName(static_cast<Landmark>(l)));
  const std::string near = nearestName(name, known);
  return "'" + name + "' is not a landmark (" + (near.empty() ? "" : "did you mean " + near + "? ") +
         "the landmarks: " + landmarkList() + ")";
}

/// The skeleton's joints (end sites excluded) closest to `names`, as "A, B, C".
std::string closestJoints(const SkeletonMotion& m, const std::vector<std::string>& names) {
  std::vector<std::string> known;
  for (const SkeletonJoint& j : m.joints)
    if (!j.end_site) known.push_back(j.name);
  std::string s;
  for (const std::string& n : closestNames(names, known, 3)) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

Vec3 unitOr(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 1e-12 ? Vec3(v / n) : fallback;
}

Vec3 horizontal(const Vec3& v) { return Vec3(v.x(), v.y(), 0.0); }

/// The knee of a two-link chain of lengths l1, l2 from `a` to `b`, bending towards `hint`. Beyond 97 %
/// of the reach the distance used saturates smoothly (C¹) towards l1 + l2, so that the knee does not
/// snap onto the line when the ankle target is out of reach (the law of cosines has an infinite slope
/// at full extension).
Vec3 twoLink(const Vec3& a, const Vec3& b, double l1, double l2, const Vec3& hint) {
  const Vec3 d = b - a;
  const double dist = d.norm();
  if (dist < 1e-9) return a + l1 * unitOr(hint, Vec3::UnitX());
  const Vec3 u = d / dist;
  Vec3 n = hint - hint.dot(u) * u;
  if (n.norm() < 1e-12) n = u.unitOrthogonal();
  n.normalize();
  const double reach = l1 + l2, knee_band = 0.03 * reach, soft_from = reach - knee_band;
  const double dc = dist > soft_from ? reach - knee_band * std::exp(-(dist - soft_from) / knee_band)
                                     : std::max(dist, std::abs(l1 - l2) + 1e-9);
  const double x = (dc * dc + l1 * l1 - l2 * l2) / (2.0 * dc);
  const double y = std::sqrt(std::max(0.0, l1 * l1 - x * x));
  return a + x * u + y * n;
}

}  // namespace

const std::vector<SkeletonNaming>& skeletonNamings() {
  // Order: pelvis, chest, head, r_shoulder, r_elbow, r_hand, l_shoulder, l_elbow, l_hand,
  //        r_hip, r_knee, r_ankle, l_hip, l_knee, l_ankle.
  // On a tie the first is chosen: Mixamo and LAFAN1 before MotionBuilder (their chest is Spine2, which
  // MotionBuilder skeletons lack), Mixamo before LAFAN1 (the same names under mixamorig:).
  static const std::vector<SkeletonNaming> tables = {
      {"cmu-asf",
       "CMU ASF/AMC (root, thorax, rhumerus, rradius, rwrist, rfemur, rtibia, rfoot)",
       {"root", "thorax", "head", "rhumerus", "rradius", "rwrist", "lhumerus", "lradius", "lwrist", "rfemur", "rtibia",
        "rfoot", "lfemur", "ltibia", "lfoot"}},
      {"cgspeed-daz",
       "CMU BVH of cgspeed, DAZ-friendly release (hip, chest, rShldr, rForeArm, rThigh, rShin)",
       {"hip", "chest", "head", "rShldr", "rForeArm", "rHand", "lShldr", "lForeArm", "lHand", "rThigh", "rShin",
        "rFoot", "lThigh", "lShin", "lFoot"}},
      {"mixamo",
       "Mixamo (mixamorig:Hips, mixamorig:Spine2, mixamorig:LeftArm; mixamorig1: ... too)",
       {"mixamorig:Hips", "mixamorig:Spine2", "mixamorig:Head", "mixamorig:RightArm", "mixamorig:RightForeArm",
        "mixamorig:RightHand", "mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand",
        "mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg",
        "mixamorig:LeftFoot"}},
      {"lafan1",
       "LAFAN1 (Ubisoft La Forge) and BVH named like it (Hips, Spine..Spine2, LeftArm, LeftForeArm, LeftUpLeg, "
       "LeftToe)",
       {"Hips", "Spine2", "Head", "RightArm", "RightForeArm", "RightHand", "LeftArm", "LeftForeArm", "LeftHand",
        "RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg", "LeftLeg", "LeftFoot"}},
      {"cgspeed-motionbuilder",
       "CMU BVH of cgspeed, MotionBuilder-friendly release (Hips, Spine1, RightArm, RightUpLeg)",
       {"Hips", "Spine1", "Head", "RightArm", "RightForeArm", "RightHand", "LeftArm", "LeftForeArm", "LeftHand",
        "RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg", "LeftLeg", "LeftFoot"}},
      // Joint centres from C3D markers (formats/mrac/formats/marker_skeleton.hpp): the landmark names.
      {"c3d-markers",
       "joint centres from C3D markers (named after the landmarks)",
       {"pelvis", "chest", "head", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand", "r_hip",
        "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle"}},
      // SMPL-family joints (AMASS .npz through a body model, formats/mrac/formats/smpl_reader.hpp): the
      // smplx package's names; the chest is the top spine joint, the hand the wrist.
      {"smpl",
       "SMPL, SMPL-H, SMPL-X joints (AMASS .npz: pelvis, spine3, left_shoulder, left_wrist, left_hip, left_ankle)",
       {"pelvis", "spine3", "head", "right_shoulder", "right_elbow", "right_wrist", "left_shoulder", "left_elbow",
        "left_wrist", "right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle"}},
      {"bandai-namco",
       "Bandai-Namco research motion dataset (Hips, Chest, UpperArm_R, UpperLeg_R)",
       {"Hips", "Chest", "Head", "UpperArm_R", "LowerArm_R", "Hand_R", "UpperArm_L", "LowerArm_L", "Hand_L",
        "UpperLeg_R", "LowerLeg_R", "Foot_R", "UpperLeg_L", "LowerLeg_L", "Foot_L"}},
      {"xsens-mvn",
       "Xsens MVN BVH export (Hips, Chest4, RightShoulder, RightElbow, RightWrist, RightHip, RightKnee)",
       {"Hips", "Chest4", "Head", "RightShoulder", "RightElbow", "RightWrist", "LeftShoulder", "LeftElbow", "LeftWrist",
        "RightHip", "RightKnee", "RightAnkle", "LeftHip", "LeftKnee", "LeftAnkle"}},
  };
  return tables;
}

bool jointHasName(const std::string& joint, const std::string& name) {
  if (iequal(joint.data(), joint.size(), name.data(), name.size())) return true;
  const size_t nc = name.rfind(':'), jc = joint.rfind(':');
  if (jc == std::string::npos) return false;
  const char* jrest = joint.data() + jc + 1;
  const size_t jrest_n = joint.size() - jc - 1;
  if (nc == std::string::npos) return iequal(jrest, jrest_n, name.data(), name.size());  // any namespace
  // "ns:rest" names "ns<digits>:rest".
  if (!iequal(jrest, jrest_n, name.data() + nc + 1, name.size() - nc - 1) || jc < nc ||
      !iequal(joint.data(), nc, name.data(), nc))
    return false;
  for (size_t k = nc; k < jc; ++k)
    if (!std::isdigit(static_cast<unsigned char>(joint[k]))) return false;
  return true;
}

int detectClipStart(const SkeletonMotion& m, const std::array<int, kLandmarkCount>& joint) {
  const int n = m.num_frames;
  if (n <= 1 || !(m.rate > 0)) return 0;
  const int horizon = std::min(n - 1, static_cast<int>(std::lround(m.rate)));  // search the first second
  const int K = std::max(3, static_cast<int>(std::lround(0.05 * m.rate)));
  const int last = std::min(n - 1, horizon + K + 1);
  std::vector<std::array<Vec3, kLandmarkCount>> x(static_cast<size_t>(last + 1));
  std::vector<Pose> X;
  for (int f = 0; f <= last; ++f) {
    skeletonForwardKinematics(m, f, X);
    for (int l = 0; l < kLandmarkCount; ++l)
      x[static_cast<size_t>(f)][static_cast<size_t>(l)] =
          joint[static_cast<size_t>(l)] >= 0 ? X[static_cast<size_t>(joint[static_cast<size_t>(l)])].p : Vec3::Zero();
  }
  auto at = [&](int f, Landmark l) -> const Vec3& { return x[static_cast<size_t>(f)][static_cast<size_t>(idx(l))]; };
  auto tpose = [&](int f) {  // both arms straight, out to the side, horizontal
    const Vec3 down = unitOr(at(f, Landmark::Pelvis) - at(f, Landmark::Chest), Vec3::Zero());
    for (int s = 0; s < 2; ++s) {
      const Vec3 d = at(f, kHand[s]) - at(f, kShoulder[s]);
      const double length =
          (at(f, kElbow[s]) - at(f, kShoulder[s])).norm() + (at(f, kHand[s]) - at(f, kElbow[s])).norm();
      const Vec3 arm = unitOr(d, down), out = unitOr(at(f, kShoulder[s]) - at(f, kShoulder[1 - s]), down);
      if (!(d.norm() > 0.9 * length && std::abs(arm.dot(down)) < 0.35 && arm.dot(out) > 0.7)) return false;
    }
    return true;
  };
  int start = 0;
  while (start < horizon && tpose(start)) ++start;
  if (start == 0) return 0;  // no T-pose: the clip starts as it is (artefacts follow converted T-poses)
  const double a_max = 150.0;  // m/s²: the DAZ arm swing and jitter are 150-3000
  auto accel = [&](int f) {  // largest landmark second difference at f (needs f - 1 >= 0, f + 1 <= last)
    double a = 0;
    for (int l = 0; l < kLandmarkCount; ++l)
      if (joint[static_cast<size_t>(l)] >= 0)
        a = std::max(a, (x[static_cast<size_t>(f + 1)][static_cast<size_t>(l)] -
                         2 * x[static_cast<size_t>(f)][static_cast<size_t>(l)] +
                         x[static_cast<size_t>(f - 1)][static_cast<size_t>(l)])
                                .norm() *
                            m.rate * m.rate);
    return a;
  };
  for (int f = start; f <= horizon; ++f) {
    bool calm = f + K + 1 <= last;
    for (int g = f + 1; calm && g <= f + K; ++g) calm = accel(g) < a_max;
    if (calm) return f;
  }
  return std::min(start, n - 1);
}

RetargetModel makeRetargetModel(const SkeletonMotion& m, const Robot& robot, const RetargetOptions& opt) {
  auto fail = [&](const std::string& what) { throw MocapError(m.source, 0, "retargeting: " + what); };
  if (m.joints.empty() || m.num_frames <= 0) fail("the clip has no frames");
  if (!m.framesConsistent())
    fail("the skeleton motion's arrays do not match its frame and joint counts (validateSkeletonMotion)");
  for (size_t j = 0; j < m.joints.size(); ++j)
    if (m.joints[j].parent >= static_cast<int>(j) || (j > 0 && m.joints[j].parent < 0) ||
        m.joints[j].track >= m.num_tracks)
      fail("joint '" + m.joints[j].name + "' breaks the skeleton's order (validateSkeletonMotion)");
  if (opt.reference_frame < 0 || opt.reference_frame >= m.num_frames)
    fail("reference frame " + std::to_string(opt.reference_frame) + " is outside the clip's " +
         std::to_string(m.num_frames) + " frames");
  RetargetModel M;

  // 1. Names.
  const auto& tables = skeletonNamings();
  std::vector<int> matched(tables.size(), 0);
  int best = 0;
  for (size_t t = 0; t < tables.size(); ++t) {
    for (const char* n : tables[t].joints) matched[t] += (n && findJoint(m, n) >= 0);
    if (matched[t] > matched[static_cast<size_t>(best)]) best = static_cast<int>(t);
  }
  const SkeletonNaming& table = tables[static_cast<size_t>(best)];
  M.naming = table.name;
  for (int l = 0; l < kLandmarkCount; ++l) {
    const char* n = table.joints[static_cast<size_t>(l)];
    M.joint[static_cast<size_t>(l)] = n ? findJoint(m, n) : -1;
  }
  // Every table's names of a landmark: what the closest skeleton joints are measured against.
  auto tableNames = [&](int l) {
    std::vector<std::string> names;
    for (const SkeletonNaming& t : tables)
      if (const char* n = t.joints[static_cast<size_t>(l)]) names.emplace_back(n);
    return names;
  };
  bool overridden = false;
  auto applyOverrides = [&](const std::vector<std::pair<std::string, std::string>>& map, const std::string& where) {
    for (const auto& [lm, jn] : map) {
      const int l = landmarkIndex(lm);
      if (l < 0) fail(where + ": " + notALandmark(lm));
      const int j = findJoint(m, jn);
      if (j < 0)
        fail(where + ": joint '" + jn + "' (for " + lm +
             ") is not in the skeleton (its closest joints: " + closestJoints(m, {jn}) + ")");
      M.joint[static_cast<size_t>(l)] = j;
      overridden = true;
    }
  };
  applyOverrides(robot.config.landmark_map, robot.config.source + " landmark_map");
  // The clip's skeleton map: errors name the map's file and line.
  std::array<bool, kLandmarkCount> by_map{};
  for (const SkeletonMapEntry& e : opt.skeleton_map.entries) {
    auto mapFail = [&](const std::string& what) {
      throw MocapError(opt.skeleton_map.source, e.line, "skeleton map: " + what);
    };
    const int l = landmarkIndex(e.landmark);
    if (l < 0) mapFail(notALandmark(e.landmark));
    if (e.joints.empty()) mapFail(e.landmark + ": no joint name given");
    int j = -1;
    for (size_t k = 0; j < 0 && k < e.joints.size(); ++k) j = findJoint(m, e.joints[k]);
    if (j < 0) {
      std::string tried;
      for (const std::string& n : e.joints) tried += (tried.empty() ? "'" : ", '") + n + "'";
      mapFail(e.landmark + ": " + (e.joints.size() == 1 ? "joint " + tried + " is not" : "none of " + tried + " is") +
              " in the skeleton of " + m.source + " (its closest joints: " + closestJoints(m, e.joints) + ")");
    }
    M.joint[static_cast<size_t>(l)] = j;
    by_map[static_cast<size_t>(l)] = true;
  }
  if (!opt.skeleton_map.empty())
    M.naming = std::all_of(by_map.begin(), by_map.end(), [](bool b) { return b; }) ? "skeleton-map"
                                                                                   : M.naming + "+skeleton-map";
  applyOverrides(opt.landmark_map, "RetargetOptions::landmark_map");
  if (overridden) M.naming += "+overrides";
  std::vector<int> missing;
  for (int l = 0; l < kLandmarkCount; ++l)
    if (M.joint[static_cast<size_t>(l)] < 0 && l != idx(Landmark::Head)) missing.push_back(l);
  if (!missing.empty()) {
    // The landmarks without a joint, every table tried with the landmarks it finds, and the skeleton's
    // joints: those closest to any table's name of each landmark missing, or (many missing) the list.
    std::string what, tried, joints;
    for (int l : missing) {
      const char* n = table.joints[static_cast<size_t>(l)];
      what += std::string(what.empty() ? "" : ", ") + landmarkName(static_cast<Landmark>(l)) +
              (n && matched[static_cast<size_t>(best)] > 0 ? std::string(" (") + n + ")" : std::string());
    }
    for (size_t t = 0; t < tables.size(); ++t)
      tried += std::string(t ? ", " : "") + tables[t].name + " " + std::to_string(matched[t]);
    if (missing.size() <= 4) {
      for (int l : missing)
        joints += std::string(joints.empty() ? "the skeleton's closest joints: " : "; ") +
                  landmarkName(static_cast<Landmark>(l)) + ": " + closestJoints(m, tableNames(l));
    } else {
      int listed = 0, all = 0;
      for (const SkeletonJoint& j : m.joints)
        if (!j.end_site && all++ < 30) joints += (listed++ ? ", " : "") + j.name;
      joints = "the skeleton's joints: " + joints + (all > listed ? ", ... (" + std::to_string(all) + ")" : "");
    }
    fail("no skeleton joint for " + what + ": " +
         (matched[static_cast<size_t>(best)] > 0 ? std::string("the naming table matching the most, ") + table.name +
                                                       (missing.size() == 1 ? ", lacks it" : ", lacks them")
                                                 : std::string("no naming table knows this skeleton")) +
         " (the tables tried, with the landmarks each finds: " + tried + "); " + joints +
         ". Name the joints with a skeleton map (mrac --skeleton-map FILE: a JSON object landmark -> joint name, "
         "docs/mocap.md) or the robot config's landmark_map");
  }

  // Leading T-pose and artefact frames; the reference counts from the first frame kept.
  M.first_frame = opt.trim_start ? detectClipStart(m, M.joint) : 0;
  if (M.first_frame + opt.reference_frame >= m.num_frames) M.first_frame = 0;
  M.reference_frame = M.first_frame + opt.reference_frame;
  M.pelvis_over_feet = opt.pelvis_over_feet;

  // 2. The robot's standing landmark placements.
  const Model& rm = robot.model;
  Data d(rm);
  forwardKinematics(rm, d, robot.standing_q);
  for (int l = 0; l <= idx(Landmark::LHand); ++l) {
    const char* name = landmarkName(static_cast<Landmark>(l));
    const int f = robot.taskFrame(name);
    if (f < 0) throw ConfigError(robot.config.source + ": task_frames." + name + ": missing (retargeting needs it)");
    M.robot_standing[static_cast<size_t>(l)] = framePlacement(rm, d, f);
  }
  for (int s = 0; s < 2; ++s) {
    const auto& legs = robot.feet[s].leg_joints;
    const size_t knee = static_cast<size_t>(robot.feet[s].knee), hip = static_cast<size_t>(robot.feet[s].hip);
    auto linkPose = [&](int j) {
      const int body = rm.bodyOfJoint(j);
      const int f = rm.frameId(rm.body_name[static_cast<size_t>(body)]);
      return f >= 0 ? framePlacement(rm, d, f) : d.oMi[static_cast<size_t>(body)];
    };
    M.robot_standing[static_cast<size_t>(idx(kHip[s]))] = linkPose(legs[hip]);
    M.robot_standing[static_cast<size_t>(idx(kKnee[s]))] = linkPose(legs[knee]);
    M.robot_standing[static_cast<size_t>(idx(kAnkle[s]))] = framePlacement(rm, d, robot.feet[s].ankle_frame);
  }
  auto P = [&](Landmark l) -> const Vec3& { return M.robot_standing[static_cast<size_t>(idx(l))].p; };
  auto R0 = [&](Landmark l) -> const Mat3& { return M.robot_standing[static_cast<size_t>(idx(l))].R; };

  // Segment lengths: robot standing, human rest pose.
  std::vector<Pose> rest;
  skeletonRestPose(m, rest);
  auto hp = [&](const std::vector<Pose>& X, Landmark l) -> const Vec3& {
    return X[static_cast<size_t>(M.joint[static_cast<size_t>(idx(l))])].p;
  };
  for (int s = 0; s < 2; ++s) {
    M.robot_upper_arm[s] = (P(kElbow[s]) - P(kShoulder[s])).norm();
    M.robot_forearm[s] = (P(kHand[s]) - P(kElbow[s])).norm();
    M.robot_thigh[s] = (P(kKnee[s]) - P(kHip[s])).norm();
    M.robot_shank[s] = (P(kAnkle[s]) - P(kKnee[s])).norm();
    M.human_upper_arm[s] = (hp(rest, kElbow[s]) - hp(rest, kShoulder[s])).norm();
    M.human_forearm[s] = (hp(rest, kHand[s]) - hp(rest, kElbow[s])).norm();
    M.human_thigh[s] = (hp(rest, kKnee[s]) - hp(rest, kHip[s])).norm();
    M.human_shank[s] = (hp(rest, kAnkle[s]) - hp(rest, kKnee[s])).norm();
    for (double len : {M.human_upper_arm[s], M.human_forearm[s], M.human_thigh[s], M.human_shank[s]})
      if (!(len > 1e-6)) fail("a limb segment of the skeleton has zero length (check the landmark joints)");
    for (double len : {M.robot_upper_arm[s], M.robot_forearm[s], M.robot_thigh[s], M.robot_shank[s]})
      if (!(len > 1e-6))
        throw ConfigError(robot.config.source + ": a limb segment between task frames has zero length");
  }
  const double human_leg = 0.5 * (M.human_thigh[0] + M.human_shank[0] + M.human_thigh[1] + M.human_shank[1]);
  const double robot_leg = 0.5 * (M.robot_thigh[0] + M.robot_shank[0] + M.robot_thigh[1] + M.robot_shank[1]);
  M.leg_scale = robot_leg / human_leg;

  // 3. Normalisation at the reference frame, for the stated up axis; with none stated, the recorded
  //    one, or the other one when only that leaves the skeleton upright.
  std::vector<Pose> X;
  skeletonForwardKinematics(m, M.reference_frame, X);
  auto normalisation = [&](UpAxis up) {
    const Mat3 A = up == UpAxis::Y ? Mat3(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX())) : Mat3::Identity();
    Vec3 left = Vec3::Zero();
    for (const auto& pair :
         {std::make_pair(Landmark::LHip, Landmark::RHip), std::make_pair(Landmark::LShoulder, Landmark::RShoulder)}) {
      const Vec3 h = horizontal(A * (hp(X, pair.first) - hp(X, pair.second)));
      if (h.norm() > 1e-6) left += h.normalized();
    }
    if (left.norm() < 1e-6) return std::optional<Pose>();  // hip and shoulder lines vertical: lying down
    const Vec3 forward = left.cross(Vec3::UnitZ());
    const Mat3 Rh(Eigen::AngleAxisd(-std::atan2(forward.y(), forward.x()), Vec3::UnitZ()));
    const Mat3 Rn = Rh * A;
    double z_min = 1e300;
    for (int s = 0; s < 2; ++s) {
      const int ankle = M.joint[static_cast<size_t>(idx(kAnkle[s]))];
      for (int j = 0; j < m.jointCount(); ++j) {
        int a = j;
        while (a > ankle) a = m.joints[static_cast<size_t>(a)].parent;  // parents precede children
        if (a == ankle) z_min = std::min(z_min, (Rn * X[static_cast<size_t>(j)].p).z());
      }
    }
    const Vec3 centre = 0.5 * Rn * (hp(X, Landmark::RAnkle) + hp(X, Landmark::LAnkle));
    const Pose N(Rn, Vec3(-centre.x(), -centre.y(), -z_min));
    // Upright: pelvis → chest and ankles → pelvis within 60° of vertical.
    const Vec3 trunk = N.R * (hp(X, Landmark::Chest) - hp(X, Landmark::Pelvis));
    const Vec3 legs = N.R * (hp(X, Landmark::Pelvis) - 0.5 * (hp(X, Landmark::RAnkle) + hp(X, Landmark::LAnkle)));
    if (!(trunk.z() > 0.5 * trunk.norm() && legs.z() > 0.5 * legs.norm())) return std::optional<Pose>();
    return std::optional<Pose>(N);
  };
  const UpAxis recorded = opt.up ? *opt.up : m.units.up;
  std::optional<Pose> N = normalisation(recorded);
  M.up = recorded;
  M.up_origin = opt.up ? "option" : "recorded";
  if (!N && !opt.up) {
    const UpAxis other = recorded == UpAxis::Y ? UpAxis::Z : UpAxis::Y;
    N = normalisation(other);
    M.up = other;
    M.up_origin = "detected";
  }
  if (!N)
    fail(std::string("the skeleton is not upright at the reference frame with ") + (recorded == UpAxis::Y ? "Y" : "Z") +
         (opt.up ? "" : (recorded == UpAxis::Y ? " or Z" : " or Y")) +
         " up (chest above pelvis above ankles): set the up axis (RetargetOptions::up) "
         "or another reference frame");
  M.N = *N;
  auto H = [&](Landmark l) {
    const int j = M.joint[static_cast<size_t>(
        idx(l == Landmark::Head && M.joint[static_cast<size_t>(idx(l))] < 0 ? Landmark::Chest : l))];
    return M.N * X[static_cast<size_t>(j)];
  };
  M.human_pelvis_ref = H(Landmark::Pelvis).p;
  for (int s = 0; s < 2; ++s) M.human_ankle_ref[static_cast<size_t>(s)] = H(kAnkle[s]).p;

  // 4. Orientation offsets and the robot's torso vectors.
  for (int l = 0; l < kLandmarkCount; ++l)
    M.C[static_cast<size_t>(l)] =
        H(static_cast<Landmark>(l)).R.transpose() * M.robot_standing[static_cast<size_t>(l)].R;
  for (auto& v : M.rigid) v.setZero();
  M.rigid[static_cast<size_t>(idx(Landmark::Chest))] =
      R0(Landmark::Chest).transpose() * (P(Landmark::Chest) - P(Landmark::Pelvis));
  M.rigid[static_cast<size_t>(idx(Landmark::Head))] =
      R0(Landmark::Head).transpose() * (P(Landmark::Head) - P(Landmark::Chest));
  for (int s = 0; s < 2; ++s) {
    M.rigid[static_cast<size_t>(idx(kShoulder[s]))] =
        R0(Landmark::Chest).transpose() * (P(kShoulder[s]) - P(Landmark::Chest));
    M.rigid[static_cast<size_t>(idx(kHip[s]))] = R0(Landmark::Pelvis).transpose() * (P(kHip[s]) - P(Landmark::Pelvis));
  }

  // 5. Task mode: what the actor's feet and trunk heading do over the clip.
  const Pose H_pelvis_ref = H(Landmark::Pelvis);
  const Mat3& C_pelvis = M.C[static_cast<size_t>(idx(Landmark::Pelvis))];
  M.heading_ref_p = horizontal(H_pelvis_ref.p);
  M.heading_ref_yaw = trunkHeadingYaw(H_pelvis_ref.R * C_pelvis);
  {
    const int jp = M.joint[static_cast<size_t>(idx(Landmark::Pelvis))];
    const int ja[2] = {M.joint[static_cast<size_t>(idx(kAnkle[0]))], M.joint[static_cast<size_t>(idx(kAnkle[1]))]};
    double yaw_prev = M.heading_ref_yaw, yaw_unwrapped = M.heading_ref_yaw;
    for (int f = M.first_frame; f < m.num_frames; ++f) {
      skeletonForwardKinematics(m, f, X);
      for (int s = 0; s < 2; ++s) {
        const double travel =
            M.leg_scale *
            horizontal(M.N.act(X[static_cast<size_t>(ja[s])].p) - M.human_ankle_ref[static_cast<size_t>(s)]).norm();
        if (travel > M.actor_foot_travel) {
          M.actor_foot_travel = travel;
          M.actor_foot_travel_at = (f - M.first_frame) / m.rate;
        }
      }
      const double yaw = trunkHeadingYaw((M.N * X[static_cast<size_t>(jp)]).R * C_pelvis);
      yaw_unwrapped += std::remainder(yaw - yaw_prev, 2 * M_PI);
      yaw_prev = yaw;
      M.actor_turn = std::max(M.actor_turn, std::abs(yaw_unwrapped - M.heading_ref_yaw));
    }
  }
  M.tasks_requested = opt.tasks;
  if (!(opt.upper_body_crouch >= 0 && opt.upper_body_crouch < 0.5))
    fail("upper_body_crouch must be in [0, 0.5) m, got " + std::to_string(opt.upper_body_crouch));
  M.upper_body_crouch = opt.upper_body_crouch;
  auto cm = [](double x) { return std::to_string(static_cast<int>(std::lround(100 * x))) + " cm"; };
  auto deg = [](double x) { return std::to_string(static_cast<int>(std::lround(x * 180 / M_PI))) + "°"; };
  const std::string feet = "the actor's feet move by up to " + cm(M.actor_foot_travel) +
                           " (robot scale) and the trunk turns by up to " + deg(M.actor_turn);
  if (opt.tasks == TaskMode::Auto) {
    const bool steps = M.actor_foot_travel > opt.foot_travel_threshold;
    M.tasks = steps ? TaskMode::UpperBody : TaskMode::WholeBody;
    M.tasks_reason = steps ? "the actor steps (" + feet + "); converted as an upper-body motion with the feet planted"
                           : "the actor stands in place (" + feet + ", under " + cm(opt.foot_travel_threshold) +
                                 "); converted as a whole-body motion";
  } else {
    M.tasks = opt.tasks;
    M.tasks_reason = std::string(taskModeName(opt.tasks)) + " as requested (" + feet + ")";
  }
  return M;
}

double trunkHeadingYaw(const Mat3& R) {
  const Vec3 f = horizontal(R.col(0)) + horizontal(R.col(1)).cross(Vec3::UnitZ());
  return std::atan2(f.y(), f.x());
}

void retargetFrame(const RetargetModel& M, RetargetData& D, const SkeletonMotion& m, int frame, LandmarkFrame& out) {
  assert(frame >= 0 && frame < m.num_frames && D.X.size() == m.joints.size());
  skeletonForwardKinematics(m, frame, D.X);
  for (int l = 0; l < kLandmarkCount; ++l) {
    int j = M.joint[static_cast<size_t>(l)];
    if (j < 0) j = M.joint[static_cast<size_t>(idx(Landmark::Chest))];  // a skeleton without a head joint
    D.H[static_cast<size_t>(l)] = M.N * D.X[static_cast<size_t>(j)];
    out.valid[static_cast<size_t>(l)] = M.joint[static_cast<size_t>(l)] >= 0;
  }
  if (M.tasks == TaskMode::UpperBody) {  // G_r G(t)⁻¹: relative to the actor's trunk heading
    const Pose& Hp = D.H[static_cast<size_t>(idx(Landmark::Pelvis))];
    const double yaw = trunkHeadingYaw(Hp.R * M.C[static_cast<size_t>(idx(Landmark::Pelvis))]);
    const Mat3 Rz = Eigen::AngleAxisd(M.heading_ref_yaw - yaw, Vec3::UnitZ()).toRotationMatrix();
    const Pose G(Rz, M.heading_ref_p - Rz * horizontal(Hp.p));
    for (Pose& h : D.H) h = G * h;
  }
  auto Hp = [&](Landmark l) -> const Vec3& { return D.H[static_cast<size_t>(idx(l))].p; };
  auto p = [&](Landmark l) -> Vec3& { return out.p[static_cast<size_t>(idx(l))]; };
  auto R = [&](Landmark l) -> Mat3& { return out.R[static_cast<size_t>(idx(l))]; };
  auto P = [&](Landmark l) -> const Vec3& { return M.robot_standing[static_cast<size_t>(idx(l))].p; };
  auto rigid = [&](Landmark l) -> const Vec3& { return M.rigid[static_cast<size_t>(idx(l))]; };

  for (int l = 0; l < kLandmarkCount; ++l)
    out.R[static_cast<size_t>(l)] = D.H[static_cast<size_t>(l)].R * M.C[static_cast<size_t>(l)];

  p(Landmark::Pelvis) = P(Landmark::Pelvis) + M.leg_scale * (Hp(Landmark::Pelvis) - M.human_pelvis_ref);
  if (M.pelvis_over_feet) {  // minus the horizontal motion of the ankle midpoint since the reference
    const Vec3 feet = 0.5 * (Hp(Landmark::RAnkle) + Hp(Landmark::LAnkle) - M.human_ankle_ref[0] - M.human_ankle_ref[1]);
    p(Landmark::Pelvis) -= M.leg_scale * horizontal(feet);
  }
  if (M.tasks == TaskMode::UpperBody) {
    // Height: at most the standing height less the crouch c (the soles stay flat: rising on tiptoe or
    // jumping would put the legs at full reach and leave the filter no room to move the torso; the
    // crouch keeps that room where the actor stands straight); squats and bows follow the actor.
    // C¹ saturation z ↦ z_c + w d / (w + d) above z_c = standing − c, d = z − z_c, w = kRise.
    constexpr double kRise = 0.01;  // m
    const double z_cap = P(Landmark::Pelvis).z() - M.upper_body_crouch;
    const double dz = p(Landmark::Pelvis).z() - z_cap;
    if (dz > 0) p(Landmark::Pelvis).z() = z_cap + kRise * dz / (kRise + dz);
    // Tilt: the pitch of a bow is kept, the roll of a weight shift (the stepping the robot does not do)
    // is not: with R_pelvis R°ᵀ = Rz(ψ) Ry(θ) Rx(φ) in the world, R_pelvis = Ry(θ) R°.
    const Mat3 rel = R(Landmark::Pelvis) * M.robot_standing[static_cast<size_t>(idx(Landmark::Pelvis))].R.transpose();
    const double theta = std::asin(std::clamp(-rel(2, 0), -1.0, 1.0));
    R(Landmark::Pelvis) = Eigen::AngleAxisd(theta, Vec3::UnitY()).toRotationMatrix() *
                          M.robot_standing[static_cast<size_t>(idx(Landmark::Pelvis))].R;
  }
  p(Landmark::Chest) = p(Landmark::Pelvis) + R(Landmark::Chest) * rigid(Landmark::Chest);
  p(Landmark::Head) = p(Landmark::Chest) + R(Landmark::Head) * rigid(Landmark::Head);
  const Vec3 forward = R(Landmark::Pelvis).col(0);
  for (int s = 0; s < 2; ++s) {
    p(kShoulder[s]) = p(Landmark::Chest) + R(Landmark::Chest) * rigid(kShoulder[s]);
    const Vec3 upper = unitOr(Hp(kElbow[s]) - Hp(kShoulder[s]), -Vec3::UnitZ());
    p(kElbow[s]) = p(kShoulder[s]) + M.robot_upper_arm[static_cast<size_t>(s)] * upper;
    const Vec3 fore = unitOr(Hp(kHand[s]) - Hp(kElbow[s]), upper);
    p(kHand[s]) = p(kElbow[s]) + M.robot_forearm[static_cast<size_t>(s)] * fore;

    p(kHip[s]) = p(Landmark::Pelvis) + R(Landmark::Pelvis) * rigid(kHip[s]);
    p(kAnkle[s]) = P(kAnkle[s]) + M.leg_scale * (Hp(kAnkle[s]) - M.human_ankle_ref[static_cast<size_t>(s)]);
    // The knee bends like the human's: its offset from the human hip-ankle line, plus a little of the
    // pelvis' forward direction so that a straight human leg still bends the robot's knee forwards.
    const Vec3 line = unitOr(Hp(kAnkle[s]) - Hp(kHip[s]), -Vec3::UnitZ());
    const Vec3 k = Hp(kKnee[s]) - Hp(kHip[s]);
    const Vec3 bend = (k - k.dot(line) * line) / M.human_thigh[static_cast<size_t>(s)];
    p(kKnee[s]) = twoLink(p(kHip[s]), p(kAnkle[s]), M.robot_thigh[static_cast<size_t>(s)],
                          M.robot_shank[static_cast<size_t>(s)], bend + 0.1 * forward);
  }
}

namespace {
// The toe point of each foot: of the ankle's descendants (parents precede children), the farthest from
// it in the rest pose.
std::array<int, 2> toeJoints(const SkeletonMotion& m, const RetargetModel& M) {
  std::vector<Pose> rest;
  skeletonRestPose(m, rest);
  std::array<int, 2> toe{};
  for (int s = 0; s < 2; ++s) {
    const int ankle = M.joint[static_cast<size_t>(idx(kAnkle[s]))];
    toe[static_cast<size_t>(s)] = ankle;
    double far = 0;
    for (int j = ankle + 1; j < m.jointCount(); ++j) {
      int a = j;
      while (a > ankle) a = m.joints[static_cast<size_t>(a)].parent;
      const double d = (rest[static_cast<size_t>(j)].p - rest[static_cast<size_t>(ankle)].p).norm();
      if (a == ankle && d > far) far = d, toe[static_cast<size_t>(s)] = j;
    }
  }
  return toe;
}
}  // namespace

namespace {
// What the frames made on demand share: the clip (the caller keeps it) and its retargeting.
struct RetargetShared {
  const SkeletonMotion& motion;
  RetargetModel model;
};

// retarget()'s frames made as they are asked for: retargetFrame of the clip's frame first_frame + i,
// low-passed (lowPassFrame) when `w` is not empty. Two rings: the raw frames (wide enough for the
// low-pass' window: every raw frame is made once when the frames are asked for in order) and the
// frames given out (kLandmarkWindow of them).
class RetargetedFrames final : public LandmarkFrameSource {
 public:
  RetargetedFrames(std::shared_ptr<const RetargetShared> shared, int n, std::vector<double> w)
      : s_(std::move(shared)), n_(n), w_(std::move(w)), data_(s_->motion),
        raw_(static_cast<size_t>(std::max<size_t>(kLandmarkWindow, w_.size() + 1))),
        out_(w_.empty() ? 0 : static_cast<size_t>(kLandmarkWindow)) {}
  int size() const override { return n_; }
  const LandmarkFrame& frame(int i) const override {
    assert(i >= 0 && i < n_);
    if (w_.empty()) return raw(i);
    Slot& o = out_[static_cast<size_t>(i) % out_.size()];
    if (o.index != i) {
      lowPassFrame([this](int j) -> const LandmarkFrame& { return raw(j); }, n_, i, w_, o.frame);
      o.index = i;
    }
    return o.frame;
  }
  std::shared_ptr<const LandmarkFrameSource> lowPassed(const std::vector<double>& w) const override {
    if (!w_.empty()) throw std::logic_error("the landmarks made on demand are low-passed once");
    return std::make_shared<RetargetedFrames>(s_, n_, w);
  }
  std::shared_ptr<const LandmarkFrameSource> prefix(int n) const override {
    return std::make_shared<RetargetedFrames>(s_, std::clamp(n, 0, n_), w_);
  }

 private:
  struct Slot {
    int index = -1;
    LandmarkFrame frame;
  };
  const LandmarkFrame& raw(int j) const {
    Slot& r = raw_[static_cast<size_t>(j) % raw_.size()];
    if (r.index != j) {
      retargetFrame(s_->model, data_, s_->motion, s_->model.first_frame + j, r.frame);
      r.index = j;
    }
    return r.frame;
  }
  std::shared_ptr<const RetargetShared> s_;
  int n_;
  std::vector<double> w_;
  mutable RetargetData data_;
  mutable std::vector<Slot> raw_, out_;
};
}  // namespace

LandmarkMotion retarget(const SkeletonMotion& motion, const Robot& robot, const RetargetOptions& options,
                        bool on_demand) {
  const auto shared =
      std::make_shared<const RetargetShared>(RetargetShared{motion, makeRetargetModel(motion, robot, options)});
  const RetargetModel& model = shared->model;
  RetargetData data(motion);
  LandmarkMotion out;
  out.rate = motion.rate;
  out.source = motion.source;
  out.tasks = model.tasks;
  out.tasks_requested = model.tasks_requested;
  out.tasks_reason = model.tasks_reason;
  out.actor_foot_travel = model.actor_foot_travel;
  out.actor_foot_travel_at = model.actor_foot_travel_at;
  out.actor_turn = model.actor_turn;
  out.leg_scale = model.leg_scale;
  for (int s = 0; s < 2; ++s) out.robot_leg_length[s] = model.robot_thigh[s] + model.robot_shank[s];
  const int n = motion.num_frames - model.first_frame;
  const bool made = on_demand && model.tasks != TaskMode::Stepping;  // stepping plans over the whole clip
  if (!made) out.frames.resize(static_cast<size_t>(n));
  const std::array<int, 2> toe = toeJoints(motion, model);
  std::array<FootTrack, 2> feet;
  for (FootTrack& t : feet) {
    t.heel.reserve(static_cast<size_t>(n));
    t.toe.reserve(static_cast<size_t>(n));
  }
  for (int f = model.first_frame; f < motion.num_frames; ++f) {
    if (made)
      skeletonForwardKinematics(motion, f, data.X);  // the feet only (the frames are made when asked for)
    else
      retargetFrame(model, data, motion, f, out.frames[static_cast<size_t>(f - model.first_frame)]);
    for (int s = 0; s < 2; ++s) {  // data.X: the skeleton's placements at f (retargetFrame's FK)
      feet[s].heel.push_back(
          model.N.act(data.X[static_cast<size_t>(model.joint[static_cast<size_t>(idx(kAnkle[s]))])].p));
      feet[s].toe.push_back(model.N.act(data.X[static_cast<size_t>(toe[static_cast<size_t>(s)])].p));
    }
  }
  if (made) out.frame_source = std::make_shared<RetargetedFrames>(shared, n, std::vector<double>());
  out.actor_contacts = detectContacts(feet, motion.rate, options.contacts);
  for (int s = 0; s < 2; ++s) {
    std::vector<double>& yaw = out.actor_foot_yaw[s];
    yaw.resize(feet[s].heel.size());
    for (size_t f = 0; f < yaw.size(); ++f) {
      const Vec3 d = feet[s].toe[f] - feet[s].heel[f];
      const double y = std::atan2(d.y(), d.x());
      yaw[f] = f == 0 ? y : yaw[f - 1] + std::remainder(y - yaw[f - 1], 2 * M_PI);  // unwrapped
    }
  }
  return out;
}

}  // namespace mrac
