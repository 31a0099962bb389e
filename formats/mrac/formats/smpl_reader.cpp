#include "mrac/formats/smpl_reader.hpp"

#include <cmath>

namespace mrac::formats {

namespace {

constexpr int kBodyJoints = 22;
constexpr long kMaxFrames = 10'000'000;  // as the other readers
constexpr long kMaxJoints = 1000;  // SMPL-X has 55
constexpr double kMaxReduceWork = 1e9;  // J × V × S of the reduction (SMPL-X: 55 × 10475 × 400 = 2.3e8)

std::string arrayList(const NpzArchive& a) {
  std::string s;
  for (const std::string& n : a.names()) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

std::string dimsText(const std::vector<long>& dims) {
  std::string s = "(";
  for (size_t k = 0; k < dims.size(); ++k)
    s += (k ? ", " : "") + (dims[k] < 0 ? std::string(k == 0 ? "frames" : "any") : std::to_string(dims[k]));
  return s + (dims.size() == 1 ? ",)" : ")");
}

// A numeric array of the expected shape (-1: any extent), every value finite.
NpyArray numeric(const NpzArchive& a, const std::string& name, const std::vector<long>& dims, const std::string& what) {
  NpyArray x = a.array(name);
  auto fail = [&](const std::string& why) -> void {
    throw MocapError(a.source(), 0, "'" + name + "' (" + what + "): " + why);
  };
  if (!x.numeric()) fail("expected numbers, got the strings of dtype '" + x.descr + "'");
  bool ok = x.shape.size() == dims.size();
  for (size_t k = 0; ok && k < dims.size(); ++k) ok = dims[k] < 0 || static_cast<long>(x.shape[k]) == dims[k];
  if (!ok) fail("expected shape " + dimsText(dims) + ", got " + x.shapeText());
  for (size_t k = 0; k < x.numbers.size(); ++k)
    if (!std::isfinite(x.numbers[k])) fail("element " + std::to_string(k) + " is not finite");
  return x;
}

NpyArray required(const NpzArchive& a, const std::string& name, const std::vector<long>& dims, const std::string& what,
                  const std::string& kind) {
  if (!a.has(name))
    throw MocapError(a.source(), 0,
                     "no '" + name + "' (" + what + "): not " + kind + " (its arrays: " + arrayList(a) + ")");
  return numeric(a, name, dims, what);
}

const std::vector<std::string>& handNames() {
  static const std::vector<std::string> n = {"index1",  "index2", "index3", "middle1", "middle2",
                                             "middle3", "pinky1", "pinky2", "pinky3",  "ring1",
                                             "ring2",   "ring3",  "thumb1", "thumb2",  "thumb3"};
  return n;
}

Eigen::Quaterniond axisAngle(double x, double y, double z) {
  const Vec3 v(x, y, z);
  const double theta = v.norm();
  if (theta < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * x, 0.5 * y, 0.5 * z).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(theta, v / theta));
}

}  // namespace

const std::vector<std::string>& smplBodyJointNames() {
  static const std::vector<std::string> n = {
      "pelvis",     "left_hip",    "right_hip",    "spine1",     "left_knee",     "right_knee",
      "spine2",     "left_ankle",  "right_ankle",  "spine3",     "left_foot",     "right_foot",
      "neck",       "left_collar", "right_collar", "head",       "left_shoulder", "right_shoulder",
      "left_elbow", "right_elbow", "left_wrist",   "right_wrist"};
  return n;
}

const std::vector<int>& smplBodyParents() {
  static const std::vector<int> p = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
  return p;
}

SmplModel readSmplModel(const NpzArchive& a) {
  const std::string kind = "an SMPL-family body model (v_template, shapedirs, J_regressor, kintree_table)";
  if (!a.has("v_template") && (a.has("poses") || a.has("trans") || a.has("pose_body")))
    throw MocapError(a.source(), 0,
                     "a motion (it has poses / trans), not a body model: the model is the SMPL, SMPL-H or SMPL-X "
                     ".npz of the model's website (docs/mocap.md)");
  SmplModel m;
  m.source = a.source();
  const NpyArray vt = required(a, "v_template", {-1, 3}, "the template vertices, V × 3", kind);
  const long V = static_cast<long>(vt.shape[0]);
  if (V < 1) throw MocapError(a.source(), 0, "'v_template' has no vertex");
  const NpyArray jr = required(a, "J_regressor", {-1, V}, "the joint regressor, J × V (dense)", kind);
  const long J = static_cast<long>(jr.shape[0]);
  if (J < kBodyJoints)
    throw MocapError(a.source(), 0,
                     "'J_regressor' has " + std::to_string(J) + " joints, an SMPL-family model at least 22");
  const NpyArray sd = required(a, "shapedirs", {V, 3, -1}, "the shape blend shapes, V × 3 × S", kind);
  const long S = static_cast<long>(sd.shape[2]);
  if (J > kMaxJoints)
    throw MocapError(a.source(), 0,
                     "'J_regressor' has " + std::to_string(J) + " joints, more than " + std::to_string(kMaxJoints) +
                         " (SMPL-X has 55)");
  if (static_cast<double>(J) * static_cast<double>(V) * static_cast<double>(S) > kMaxReduceWork)
    throw MocapError(a.source(), 0,
                     std::to_string(J) + " joints × " + std::to_string(V) + " vertices × " + std::to_string(S) +
                         " shape directions: more than 1e9 (SMPL-X: 2.3e8), not an SMPL-family model");
  const NpyArray kt = required(a, "kintree_table", {2, J}, "parents and joint ids, 2 × J", kind);
  m.num_vertices = static_cast<int>(V);
  m.num_shapes = static_cast<int>(S);
  m.parents.resize(static_cast<size_t>(J));
  for (long j = 0; j < J; ++j) {
    const double p = kt.numbers[static_cast<size_t>(j)], id = kt.numbers[static_cast<size_t>(J + j)];
    if (id != static_cast<double>(j))
      throw MocapError(a.source(), 0,
                       "'kintree_table': row 1 must number the joints 0.." + std::to_string(J - 1) + ", column " +
                           std::to_string(j) + " holds " + std::to_string(id));
    const bool inside = p >= 0 && p < static_cast<double>(J) && p == std::floor(p);
    if (j == 0) {
      if (inside) throw MocapError(a.source(), 0, "'kintree_table': the root (joint 0) has a parent");
      m.parents[0] = -1;
    } else if (!inside || p >= static_cast<double>(j)) {
      throw MocapError(a.source(), 0,
                       "'kintree_table': joint " + std::to_string(j) + " has parent " + std::to_string(p) +
                           " (expected a joint before it)");
    } else {
      m.parents[static_cast<size_t>(j)] = static_cast<int>(p);
    }
  }
  for (int j = 0; j < kBodyJoints; ++j)
    if (m.parents[static_cast<size_t>(j)] != smplBodyParents()[static_cast<size_t>(j)])
      throw MocapError(a.source(), 0,
                       "'kintree_table': joint " + std::to_string(j) + " (" +
                           smplBodyJointNames()[static_cast<size_t>(j)] + ") has parent " +
                           std::to_string(m.parents[static_cast<size_t>(j)]) + ", the SMPL body tree " +
                           std::to_string(smplBodyParents()[static_cast<size_t>(j)]) + ": not an SMPL-family skeleton");
  m.family = J == 24 ? "SMPL" : J == 52 ? "SMPL-H" : J == 55 ? "SMPL-X" : "SMPL-family";
  m.names = smplBodyJointNames();
  if (J == 24) {
    m.names.insert(m.names.end(), {"left_hand", "right_hand"});
  } else if (J == 52 || J == 55) {
    if (J == 55) m.names.insert(m.names.end(), {"jaw", "left_eye_smplhf", "right_eye_smplhf"});
    for (const char* side : {"left_", "right_"})
      for (const std::string& h : handNames()) m.names.push_back(side + h);
  }
  for (long j = static_cast<long>(m.names.size()); j < J; ++j) m.names.push_back("joint" + std::to_string(j));
  // J_template = R · v_template, J_shapedirs = R · shapedirs (the regressor is sparse: zeros skipped).
  m.joint_template = Eigen::MatrixXd::Zero(J, 3);
  m.joint_shapedirs = Eigen::MatrixXd::Zero(3 * J, S);
  for (long j = 0; j < J; ++j)
    for (long v = 0; v < V; ++v) {
      const double w = jr.numbers[static_cast<size_t>(j * V + v)];
      if (w == 0.0) continue;
      for (long c = 0; c < 3; ++c) {
        m.joint_template(j, c) += w * vt.numbers[static_cast<size_t>(3 * v + c)];
        const double* d = &sd.numbers[static_cast<size_t>((3 * v + c) * S)];
        for (long s = 0; s < S; ++s) m.joint_shapedirs(3 * j + c, s) += w * d[s];
      }
    }
  return m;
}

SmplModel readSmplModelFile(const std::string& path) { return readSmplModel(NpzArchive::fromFile(path)); }

Eigen::MatrixXd smplRestJoints(const SmplModel& m, const Eigen::VectorXd& betas) {
  if (betas.size() > m.num_shapes)
    throw MocapError(m.source, 0,
                     "the motion's betas have " + std::to_string(betas.size()) +
                         " values, the body model's shapedirs " + std::to_string(m.num_shapes) +
                         ": use the model of the motion's family (SMPL-H for AMASS " +
                         "SMPL+H G, SMPL-X for AMASS SMPL-X)");
  const Eigen::VectorXd d = m.joint_shapedirs.leftCols(betas.size()) * betas;  // 3J
  Eigen::MatrixXd J = m.joint_template;
  for (int j = 0; j < m.jointCount(); ++j)
    for (int c = 0; c < 3; ++c) J(j, c) += d(3 * j + c);
  return J;
}

SmplMotion readSmplMotion(const NpzArchive& a, const SmplModel& model) {
  const std::string kind = "an AMASS / SMPL-family motion (poses, trans, betas, mocap_framerate)";
  if (a.has("v_template") || a.has("J_regressor"))
    throw MocapError(a.source(), 0,
                     "a body model (it has v_template / J_regressor), not a motion: give it with --body-model");
  SmplMotion s;
  s.source = a.source();
  const NpyArray trans = required(a, "trans", {-1, 3}, "the root translation per frame, frames × 3", kind);
  const long N = static_cast<long>(trans.shape[0]);
  if (N < 1) throw MocapError(a.source(), 0, "'trans' has no frame");
  if (N > kMaxFrames)
    throw MocapError(a.source(), 0,
                     "'trans' has " + std::to_string(N) + " frames, more than " + std::to_string(kMaxFrames) +
                         " (the readers' limit)");
  s.num_frames = static_cast<int>(N);
  s.trans = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(trans.numbers.data(), N, 3);
  // Frame rate: SMPL-H AMASS spells it mocap_framerate, SMPL-X AMASS mocap_frame_rate.
  const std::string rate_key = a.has("mocap_framerate") ? "mocap_framerate" : "mocap_frame_rate";
  if (!a.has(rate_key))
    throw MocapError(a.source(), 0,
                     "no 'mocap_framerate' (or 'mocap_frame_rate'), the frame rate: not " + kind +
                         " (its arrays: " + arrayList(a) + ")");
  const NpyArray rate = a.array(rate_key);
  if (!rate.numeric() || rate.size() != 1)
    throw MocapError(a.source(), 0, "'" + rate_key + "': expected one number, got shape " + rate.shapeText());
  s.rate = rate.numbers[0];
  if (!(s.rate >= 1 && s.rate <= 10000))
    throw MocapError(a.source(), 0, "'" + rate_key + "' = " + std::to_string(s.rate) + ": expected 1 to 10000 Hz");
  if (!a.has("betas"))
    throw MocapError(a.source(), 0, "no 'betas' (the body shape): not " + kind + " (its arrays: " + arrayList(a) + ")");
  const NpyArray betas = a.array("betas");
  if (!betas.numeric() || !(betas.shape.size() == 1 || (betas.shape.size() == 2 && betas.shape[0] == 1)))
    throw MocapError(a.source(), 0, "'betas': expected shape (B,) or (1, B), got " + betas.shapeText());
  s.betas = Eigen::Map<const Eigen::VectorXd>(betas.numbers.data(), static_cast<long>(betas.numbers.size()));
  if (!s.betas.allFinite()) throw MocapError(a.source(), 0, "'betas': a value is not finite");
  if (s.betas.size() > model.num_shapes) smplRestJoints(model, s.betas);  // throws, naming both counts
  if (a.has("gender")) {
    const NpyArray g = a.array("gender");
    if (!g.numeric() && g.size() == 1) s.gender = g.strings[0];
  }
  const long J = model.jointCount();
  s.pose = Eigen::MatrixXd::Zero(N, 3 * J);
  auto copy = [&](const NpyArray& x, long cols, long first_joint) {
    for (long f = 0; f < N; ++f)
      for (long c = 0; c < cols; ++c)
        s.pose(f, 3 * first_joint + c) = x.numbers[static_cast<size_t>(f * static_cast<long>(x.shape[1]) + c)];
  };
  long K = 0;  // joints in poses
  NpyArray poses;
  if (a.has("poses")) {
    poses = numeric(a, "poses", {N, -1}, "axis-angle per joint, frames × 3·joints");
    if (poses.shape[1] % 3 != 0 || poses.shape[1] < 3 * kBodyJoints)
      throw MocapError(a.source(), 0,
                       "'poses' (axis-angle per joint, frames × 3·joints): expected at least 66 columns (the 22 body "
                       "joints) and a multiple of 3, got shape " +
                           poses.shapeText());
    K = static_cast<long>(poses.shape[1]) / 3;
  }
  if (a.has("root_orient") && a.has("pose_body")) {
    copy(numeric(a, "root_orient", {N, 3}, "the root's axis-angle, frames × 3"), 3, 0);
    copy(numeric(a, "pose_body", {N, 63}, "axis-angle of the 21 body joints, frames × 63"), 63, 1);
    s.layout = "root_orient+pose_body";
  } else if (K > 0) {
    copy(poses, 3 * kBodyJoints, 0);
    s.layout = "poses";
  } else {
    throw MocapError(a.source(), 0,
                     "no 'poses' (axis-angle, frames × 3·joints) nor 'root_orient' + 'pose_body': not " + kind +
                         " (its arrays: " + arrayList(a) + ")");
  }
  // Joints 22..: the model's own layout in poses, else the SMPL-X split keys.
  if (K == J && J > kBodyJoints) {
    for (long f = 0; f < N; ++f)
      for (long c = 3 * kBodyJoints; c < 3 * J; ++c) s.pose(f, c) = poses.numbers[static_cast<size_t>(f * 3 * K + c)];
    if (s.layout != "poses") s.layout += "+poses";
    s.posed_joints = static_cast<int>(J);
  } else if (J == 55 || J == 52) {
    const long hands = J == 55 ? 25 : 22;
    if (J == 55 && a.has("pose_jaw")) {
      copy(numeric(a, "pose_jaw", {N, 3}, "the jaw's axis-angle, frames × 3"), 3, 22);
      s.layout += "+pose_jaw";
      s.posed_joints += 1;
    }
    if (J == 55 && a.has("pose_eye")) {
      copy(numeric(a, "pose_eye", {N, 6}, "the eyes' axis-angle, frames × 6"), 6, 23);
      s.layout += "+pose_eye";
      s.posed_joints += 2;
    }
    if (a.has("pose_hand")) {
      copy(numeric(a, "pose_hand", {N, 90}, "the 30 finger joints' axis-angle, frames × 90"), 90, hands);
      s.layout += "+pose_hand";
      s.posed_joints += 30;
    }
  }
  return s;
}

SkeletonMotion smplSkeleton(const SmplModel& model, const SmplMotion& s, double metres_per_unit) {
  const double k = metres_per_unit > 0 ? metres_per_unit : 1.0;
  const Eigen::MatrixXd J = k * smplRestJoints(model, s.betas);
  const int nj = model.jointCount();
  if (s.pose.cols() != 3 * nj || s.pose.rows() != s.num_frames || s.trans.rows() != s.num_frames)
    throw MocapError(s.source, 0, "the motion was laid out for another body model");
  SkeletonMotion m;
  m.source = s.source;
  m.rate = s.rate;
  m.units.metres_per_unit = k;
  m.units.length_unit = metres_per_unit > 0 ? "x" + std::to_string(k) : "m";
  m.units.length_origin = metres_per_unit > 0 ? "option" : "declared";
  m.units.up = UpAxis::Z;
  m.joints.resize(static_cast<size_t>(nj));
  for (int j = 0; j < nj; ++j) {
    SkeletonJoint& sj = m.joints[static_cast<size_t>(j)];
    sj.name = model.names[static_cast<size_t>(j)];
    sj.parent = model.parents[static_cast<size_t>(j)];
    sj.offset = sj.parent < 0 ? Vec3(J.row(j).transpose()) : Vec3((J.row(j) - J.row(sj.parent)).transpose());
    sj.track = j == 0 ? 0 : -1;
  }
  m.num_tracks = 1;
  m.num_frames = s.num_frames;
  m.rotations.resize(static_cast<size_t>(s.num_frames) * static_cast<size_t>(nj));
  m.translations.resize(static_cast<size_t>(s.num_frames));
  for (int f = 0; f < s.num_frames; ++f) {
    for (int j = 0; j < nj; ++j)
      m.rotation(f, j) = axisAngle(s.pose(f, 3 * j), s.pose(f, 3 * j + 1), s.pose(f, 3 * j + 2));
    m.translations[static_cast<size_t>(f)] = k * Vec3(s.trans.row(f).transpose()) + Vec3(J.row(0).transpose());
  }
  validateSkeletonMotion(m);
  return m;
}

SkeletonMotion readSmplMotionFile(const std::string& path, const SmplModel& model, double metres_per_unit) {
  return smplSkeleton(model, readSmplMotion(NpzArchive::fromFile(path), model), metres_per_unit);
}

}  // namespace mrac::formats
