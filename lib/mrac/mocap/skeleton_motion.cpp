#include "mrac/mocap/skeleton_motion.hpp"

#include <algorithm>
#include <cmath>

namespace mrac {

namespace {
std::string errorText(const std::string& file, long line, const std::string& what) {
  return line > 0 ? file + ":" + std::to_string(line) + ": " + what : file + ": " + what;
}
}  // namespace

MocapError::MocapError(const std::string& file, long line, const std::string& what)
    : std::runtime_error(errorText(file, line, what)), file_(file), line_(line) {}

const char* channelName(Channel c) {
  static const char* names[6] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  return names[static_cast<int>(c)];
}

int SkeletonMotion::jointIndex(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == name) return static_cast<int>(j);
  return -1;
}

int SkeletonMotion::addFrame() {
  if (spill && static_cast<int>(rotations.size() / std::max<size_t>(joints.size(), 1)) >= kMotionBlock) spillFrames();
  rotations.resize(rotations.size() + joints.size(), Eigen::Quaterniond::Identity());
  for (const auto& j : joints)
    if (j.track >= 0) translations.push_back(j.offset);
  return num_frames++;
}

void SkeletonMotion::spillFrames() {
  if (!spill) throw std::logic_error(source + ": spillFrames without a spill");
  const size_t nj = joints.size(), nt = static_cast<size_t>(num_tracks), width = 4 * nj + 3 * nt;
  const int n = num_frames - spilled_frames;
  if (n <= 0) return;
  // Frames are spilled in blocks that start at multiples of kMotionBlock (spilledBlock reads them so).
  if (spilled_frames % kMotionBlock != 0 && n > 0)
    throw std::logic_error(source + ": frames spilled after a part block");
  std::vector<double> row(width * static_cast<size_t>(n));
  for (int f = 0; f < n; ++f) {
    double* x = row.data() + static_cast<size_t>(f) * width;
    for (size_t j = 0; j < nj; ++j) {
      const Eigen::Quaterniond& q = rotations[static_cast<size_t>(f) * nj + j];
      x[4 * j] = q.w(), x[4 * j + 1] = q.x(), x[4 * j + 2] = q.y(), x[4 * j + 3] = q.z();
    }
    for (size_t t = 0; t < nt; ++t)
      for (int c = 0; c < 3; ++c)
        x[4 * nj + 3 * t + static_cast<size_t>(c)] = translations[static_cast<size_t>(f) * nt + t](c);
  }
  spill->append(row.data(), row.size());
  spilled_frames = num_frames;
  rotations.clear();
  translations.clear();
}

const SkeletonMotion::Block& SkeletonMotion::spilledBlock(int frame) const {
  const int first = frame - frame % kMotionBlock;
  if (block_.first == first) return block_;
  const size_t nj = joints.size(), nt = static_cast<size_t>(num_tracks), width = 4 * nj + 3 * nt;
  const int n = std::min(kMotionBlock, spilled_frames - first);
  std::vector<double> row(width * static_cast<size_t>(n));
  spill->read(static_cast<size_t>(first) * width, row.data(), row.size());
  block_.first = -1;  // until read whole
  block_.rotations.resize(static_cast<size_t>(n) * nj);
  block_.translations.resize(static_cast<size_t>(n) * nt);
  for (int f = 0; f < n; ++f) {
    const double* x = row.data() + static_cast<size_t>(f) * width;
    for (size_t j = 0; j < nj; ++j)
      block_.rotations[static_cast<size_t>(f) * nj + j] =
          Eigen::Quaterniond(x[4 * j], x[4 * j + 1], x[4 * j + 2], x[4 * j + 3]);
    for (size_t t = 0; t < nt; ++t)
      block_.translations[static_cast<size_t>(f) * nt + t] =
          Vec3(x[4 * nj + 3 * t], x[4 * nj + 3 * t + 1], x[4 * nj + 3 * t + 2]);
  }
  block_.first = first;
  return block_;
}

void SkeletonMotion::releaseFrames() {
  std::vector<Eigen::Quaterniond>().swap(rotations);
  std::vector<Vec3>().swap(translations);
  block_ = Block();
  spill.reset();
  spilled_frames = 0;
}

bool SkeletonMotion::framesConsistent() const {
  const size_t held = static_cast<size_t>(num_frames - spilled_frames);
  return spilled_frames >= 0 && spilled_frames <= num_frames && (spilled_frames == 0 || spill) &&
         rotations.size() == held * joints.size() && translations.size() == held * static_cast<size_t>(num_tracks);
}

void SkeletonMotion::keepFrames(int first, int count) {
  if (spilled_frames > 0) throw std::logic_error(source + ": keepFrames of a spilled motion");
  if (first < 0 || count < 0 || first + count > num_frames)
    throw MocapError(source, 0,
                     "frames [" + std::to_string(first) + ", " + std::to_string(first + count) +
                         ") are outside the clip's " + std::to_string(num_frames) + " frames");
  const size_t nj = joints.size(), nt = static_cast<size_t>(num_tracks);
  rotations.erase(rotations.begin(), rotations.begin() + static_cast<long>(first * nj));
  rotations.resize(static_cast<size_t>(count) * nj);
  translations.erase(translations.begin(), translations.begin() + static_cast<long>(first * nt));
  translations.resize(static_cast<size_t>(count) * nt);
  num_frames = count;
}

void validateSkeletonMotion(const SkeletonMotion& m) {
  auto fail = [&](const std::string& what) { throw MocapError(m.source, 0, what); };
  if (m.joints.empty()) fail("the skeleton has no joints");
  if (!(m.rate > 0) || !std::isfinite(m.rate)) fail("frame rate " + std::to_string(m.rate) + " is not positive");
  int tracks = 0;
  std::vector<int> children(m.joints.size(), 0);
  for (size_t j = 0; j < m.joints.size(); ++j) {
    const SkeletonJoint& J = m.joints[j];
    if (j == 0 && J.parent != -1) fail("joint 0 ('" + J.name + "') must be the root");
    if (j > 0 && (J.parent < 0 || J.parent >= static_cast<int>(j)))
      fail("joint '" + J.name + "': parent index " + std::to_string(J.parent) + " must precede it");
    if (j > 0) ++children[static_cast<size_t>(J.parent)];
    if (!J.offset.allFinite()) fail("joint '" + J.name + "': offset is not finite");
    if (J.track >= 0) {
      if (J.track != tracks) fail("joint '" + J.name + "': translation tracks must be numbered in joint order");
      ++tracks;
    }
    if (J.end_site && J.track >= 0) fail("end site '" + J.name + "' cannot have an animated translation");
  }
  for (size_t j = 0; j < m.joints.size(); ++j)
    if (m.joints[j].end_site && children[j] > 0) fail("end site '" + m.joints[j].name + "' has children");
  if (tracks != m.num_tracks)
    fail("num_tracks is " + std::to_string(m.num_tracks) + ", the joints have " + std::to_string(tracks));
  if (!m.framesConsistent())
    fail("expected " + std::to_string(m.num_frames) + " frames of " + std::to_string(m.joints.size()) +
         " rotations and " + std::to_string(m.num_tracks) + " translations, got " + std::to_string(m.spilled_frames) +
         " spilled and " + std::to_string(m.rotations.size()) + " rotations, " + std::to_string(m.translations.size()) +
         " translations in memory");
  for (int f = 0; f < m.num_frames; ++f)
    for (int j = 0; j < m.jointCount(); ++j) {
      const Eigen::Quaterniond& q = m.rotation(f, j);
      if (!q.coeffs().allFinite() || std::abs(q.squaredNorm() - 1.0) > 1e-9)
        fail("frame " + std::to_string(f) + ", joint '" + m.joints[static_cast<size_t>(j)].name +
             "': rotation is not a unit quaternion");
      if (m.joints[static_cast<size_t>(j)].track >= 0 && !m.localTranslation(f, j).allFinite())
        fail("frame " + std::to_string(f) + ": translation is not finite");
    }
}

Eigen::Quaterniond eulerToQuaternion(const std::array<int, 3>& axes, const Vec3& angles) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int k = 0; k < 3; ++k) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angles(k), Vec3::Unit(axes[k])));
  return q;
}

Vec3 rotationToEuler(const Mat3& R, const std::array<int, 3>& axes) {
  // R = R_i(a) R_j(b) R_k(c); s = +1 for a cyclic (i, j, k), -1 otherwise. Then
  //   R_ik = s sin b,   (R_jk, R_kk) = cos b (-s sin a, cos a),   (R_ij, R_ii) = cos b (-s sin c, cos c).
  const int i = axes[0], j = axes[1], k = axes[2];
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double cb = std::hypot(R(i, i), R(i, j));
  Vec3 out;
  out(1) = std::atan2(s * R(i, k), cb);
  if (cb > 1e-12) {
    out(0) = std::atan2(-s * R(j, k), R(k, k));
    out(2) = std::atan2(-s * R(i, j), R(i, i));
  } else {  // gimbal lock: only a ± c is defined; c = 0, R = R_i(a) R_j(b) gives (R_kj, R_jj) = (s sin a, cos a)
    out(0) = std::atan2(s * R(k, j), R(j, j));
    out(2) = 0.0;
  }
  return out;
}

}  // namespace mrac
