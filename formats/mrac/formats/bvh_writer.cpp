#include "mrac/formats/bvh_writer.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace mrac::formats {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

/// Shortest text that reads back to the same double.
void putNumber(std::string& s, double x) {
  if (x == 0) x = 0.0;  // no "-0"
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x);
  s.append(buf, r.ptr);
}

struct Layout {
  std::vector<Channel> channels;
  std::array<int, 3> rot_axes{2, 0, 1};  // a full permutation: the written axes first, then the others
  int n_rot = 0;
};

Layout layoutOf(const SkeletonJoint& J) {
  Layout L;
  if (J.end_site) return L;
  if (J.channels.empty()) {
    if (J.track >= 0) L.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition};
    for (Channel c : {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation}) L.channels.push_back(c);
  } else {
    bool has_pos = false;
    for (Channel c : J.channels) has_pos |= !isRotation(c);
    if (J.track >= 0 && !has_pos) L.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition};
    for (Channel c : J.channels)
      if (isRotation(c) || J.track >= 0) L.channels.push_back(c);
  }
  bool used[3] = {false, false, false};
  for (Channel c : L.channels)
    if (isRotation(c)) {
      L.rot_axes[static_cast<size_t>(L.n_rot++)] = channelAxis(c);
      used[channelAxis(c)] = true;
    }
  int k = L.n_rot;
  for (int a = 0; a < 3; ++a)
    if (!used[a]) L.rot_axes[static_cast<size_t>(k++)] = a;
  return L;
}

/// Appends rotation axes to the layout until every rotation of the clip fits it.
void widenForMotion(const SkeletonMotion& m, int j, Layout& L) {
  if (L.n_rot == 3 || m.joints[static_cast<size_t>(j)].end_site) return;
  for (int f = 0; f < m.num_frames; ++f) {
    const Mat3 R = m.rotation(f, j).toRotationMatrix();
    const Vec3 e = rotationToEuler(R, L.rot_axes);
    bool fits = true;
    for (int k = L.n_rot; k < 3; ++k) fits &= std::abs(e(k)) < 1e-12;
    if (!fits) {
      for (int k = L.n_rot; k < 3; ++k)
        L.channels.push_back(static_cast<Channel>(3 + L.rot_axes[static_cast<size_t>(k)]));
      L.n_rot = 3;
      return;
    }
  }
}

}  // namespace

void writeBvh(const SkeletonMotion& m, std::ostream& out, const BvhWriteOptions& opt) {
  validateSkeletonMotion(m);
  const double mpu = opt.metres_per_unit > 0 ? opt.metres_per_unit : m.units.metres_per_unit;
  const size_t n = m.joints.size();
  std::vector<std::vector<int>> children(n);
  for (size_t j = 1; j < n; ++j) children[static_cast<size_t>(m.joints[j].parent)].push_back(static_cast<int>(j));
  std::vector<Layout> layout(n);
  for (size_t j = 0; j < n; ++j) {
    layout[j] = layoutOf(m.joints[j]);
    widenForMotion(m, static_cast<int>(j), layout[j]);
  }

  // Hierarchy, depth first; `order` is the joint order of the channels in a frame line.
  std::vector<int> order;
  std::string s;
  s += "HIERARCHY\n";
  struct Item {
    int joint;
    bool close;
  };
  std::vector<Item> stack{{0, false}};
  int depth = 0;
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const std::string indent(static_cast<size_t>(2 * depth), ' ');
    if (it.close) {
      --depth;
      s += std::string(static_cast<size_t>(2 * depth), ' ') + "}\n";
      continue;
    }
    const SkeletonJoint& J = m.joints[static_cast<size_t>(it.joint)];
    if (J.end_site)
      s += indent + "End Site\n";
    else
      s += indent + (J.parent < 0 ? "ROOT " : "JOINT ") + J.name + "\n";
    s += indent + "{\n";
    s += indent + "  OFFSET ";
    for (int k = 0; k < 3; ++k) {
      if (k) s += ' ';
      putNumber(s, J.offset(k) / mpu);
    }
    s += '\n';
    if (!J.end_site) {
      order.push_back(it.joint);
      s += indent + "  CHANNELS " + std::to_string(layout[static_cast<size_t>(it.joint)].channels.size());
      for (Channel c : layout[static_cast<size_t>(it.joint)].channels) s += std::string(" ") + channelName(c);
      s += '\n';
    }
    ++depth;
    stack.push_back({it.joint, true});
    const auto& ch = children[static_cast<size_t>(it.joint)];
    for (auto c = ch.rbegin(); c != ch.rend(); ++c) stack.push_back({*c, false});
  }
  s += "MOTION\nFrames: " + std::to_string(m.num_frames) + "\nFrame Time: ";
  putNumber(s, 1.0 / m.rate);
  s += '\n';
  out << s;

  for (int f = 0; f < m.num_frames; ++f) {
    s.clear();
    bool first = true;
    for (int j : order) {
      const Layout& L = layout[static_cast<size_t>(j)];
      const Vec3 t = m.localTranslation(f, j) / mpu;
      Vec3 e = Vec3::Zero();
      if (L.n_rot > 0) e = rotationToEuler(m.rotation(f, j).toRotationMatrix(), L.rot_axes) * kRadToDeg;
      int r = 0;
      for (Channel c : L.channels) {
        if (!first) s += ' ';
        first = false;
        putNumber(s, isRotation(c) ? e(r++) : t(channelAxis(c)));
      }
    }
    s += '\n';
    out << s;
  }
}

std::string writeBvhString(const SkeletonMotion& motion, const BvhWriteOptions& options) {
  std::ostringstream out;
  writeBvh(motion, out, options);
  return out.str();
}

void writeBvhFile(const SkeletonMotion& motion, const std::string& path, const BvhWriteOptions& options) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw MocapError(path, 0, "cannot open the file for writing");
  writeBvh(motion, out, options);
  out.flush();
  if (!out) throw MocapError(path, 0, "write failed");
}

}  // namespace mrac::formats
