#include "mrac/formats/asf_amc_reader.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "mrac/formats/mocap_text.hpp"

namespace mrac::formats {

using detail::iequals;
using detail::LineReader;
using detail::nextToken;
using detail::quoted;

namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr size_t kMaxBones = 100000;  // as the BVH reader's joints: a larger skeleton is refused

/// The line without its comment, commas and parentheses (white space in ASF).
std::string cleaned(const std::string& line) {
  std::string s = line.substr(0, line.find('#'));
  for (char& c : s)
    if (c == ',' || c == '(' || c == ')') c = ' ';
  return s;
}

std::vector<std::string_view> tokens(const std::string& s) {
  std::vector<std::string_view> out;
  std::string_view rest = s;
  for (std::string_view t = nextToken(rest); !t.empty(); t = nextToken(rest)) out.push_back(t);
  return out;
}

int axisLetter(char c) {
  if (c == 'x' || c == 'X') return 0;
  if (c == 'y' || c == 'Y') return 1;
  if (c == 'z' || c == 'Z') return 2;
  return -1;
}

/// "XYZ" → {0, 1, 2}; false unless three different axis letters.
bool parseAxisOrder(std::string_view t, std::array<int, 3>& order) {
  if (t.size() != 3) return false;
  bool used[3] = {false, false, false};
  for (size_t k = 0; k < 3; ++k) {
    const int a = axisLetter(t[k]);
    if (a < 0 || used[a]) return false;
    used[a] = true;
    order[k] = a;
  }
  return true;
}

/// Rotations about fixed axes applied in the order written, `angles` given per axis (x, y, z):
/// order {a0, a1, a2} gives R = R_a2(angles(a2)) R_a1(angles(a1)) R_a0(angles(a0)).
Eigen::Quaterniond fixedAxes(const std::array<int, 3>& order, const Vec3& angles) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int a : order) q = Eigen::Quaterniond(Eigen::AngleAxisd(angles(a), Vec3::Unit(a))) * q;
  return q;
}

Vec3 vec3(const LineReader& r, const std::vector<std::string_view>& t, size_t first, const std::string& what) {
  if (t.size() < first + 3) r.fail(what + " needs 3 numbers, got " + std::to_string(t.size() - first));
  Vec3 v;
  for (int k = 0; k < 3; ++k) v(k) = r.parseNumber(t[first + static_cast<size_t>(k)], what + " " + "xyz"[k]);
  return v;
}

}  // namespace

int AsfSkeleton::boneIndex(const std::string& n) const {
  for (size_t b = 0; b < bones.size(); ++b)
    if (bones[b].name == n) return static_cast<int>(b);
  return -1;
}

AsfSkeleton readAsf(std::istream& in, const std::string& source) {
  LineReader r(in, source);
  AsfSkeleton sk;
  sk.source = source;
  enum class Section { None, Units, Documentation, Root, BoneData, Hierarchy, Other } section = Section::None;
  bool in_bone = false, in_hierarchy = false, have_hierarchy = false, have_order = false;
  bool have_name = false, have_dir = false, have_len = false;
  Vec3 raw_axis = Vec3::Zero();
  Vec3 raw_root_orientation = Vec3::Zero();
  std::vector<Vec3> raw_axes;
  std::vector<std::vector<int>> children;  // index 0 = root, b + 1 = bone b
  std::vector<long> hierarchy_line;
  long hierarchy_begin = 0;
  std::unordered_map<std::string, int> bone_index;  // name → bone (boneIndex is a linear search)
  auto findBone = [&](const std::string& n) {
    const auto it = bone_index.find(n);
    return it == bone_index.end() ? -1 : it->second;
  };

  while (r.next()) {
    const std::string s = cleaned(r.line());
    const std::vector<std::string_view> t = tokens(s);
    if (t.empty()) continue;
    if (t[0].front() == ':') {
      if (in_bone)
        r.fail("a new section begins inside the bone block opened at line " + std::to_string(sk.bones.back().line));
      if (in_hierarchy)
        r.fail("a new section begins inside :hierarchy (opened at line " + std::to_string(hierarchy_begin) + ")");
      const std::string_view k = t[0];
      if (iequals(k, ":units"))
        section = Section::Units;
      else if (iequals(k, ":documentation"))
        section = Section::Documentation;
      else if (iequals(k, ":root"))
        section = Section::Root;
      else if (iequals(k, ":bonedata"))
        section = Section::BoneData;
      else if (iequals(k, ":hierarchy"))
        section = Section::Hierarchy;
      else if (iequals(k, ":name")) {
        section = Section::Other;
        if (t.size() > 1) sk.name = std::string(t[1]);
      } else
        section = Section::Other;  // :version, :skin and others carry nothing we use
      continue;
    }
    const std::string_view k = t[0];
    switch (section) {
      case Section::Units:
        if (iequals(k, "length")) {
          if (t.size() < 2) r.fail("length needs a value");
          sk.length = r.parseNumber(t[1], "the length unit");
          if (!(sk.length > 0)) r.fail("the length unit must be positive, got " + quoted(t[1]));
        } else if (iequals(k, "mass")) {
          if (t.size() < 2) r.fail("mass needs a value");
          sk.mass = r.parseNumber(t[1], "the mass unit");
        } else if (iequals(k, "angle")) {
          if (t.size() < 2) r.fail("angle needs 'deg' or 'rad'");
          if (iequals(t[1], "deg"))
            sk.degrees = true;
          else if (iequals(t[1], "rad"))
            sk.degrees = false;
          else
            r.fail("expected angle 'deg' or 'rad', got " + quoted(t[1]));
        }
        break;
      case Section::Root:
        if (iequals(k, "order")) {
          sk.root_order.clear();
          bool seen[6] = {false, false, false, false, false, false};
          for (size_t i = 1; i < t.size(); ++i) {
            const std::string_view d = t[i];
            const int a = d.size() == 2 ? axisLetter(d[1]) : -1;
            const bool rot = d.size() == 2 && (d[0] == 'r' || d[0] == 'R');
            const bool tra = d.size() == 2 && (d[0] == 't' || d[0] == 'T');
            if (a < 0 || !(rot || tra))
              r.fail("unknown root order token " + quoted(d) + " (expected TX TY TZ RX RY RZ)");
            if (seen[(rot ? 3 : 0) + a]) r.fail("root order token " + quoted(d) + " appears twice");
            seen[(rot ? 3 : 0) + a] = true;
            sk.root_order.push_back({rot, a});
          }
          have_order = true;
        } else if (iequals(k, "axis")) {
          if (t.size() < 2 || !parseAxisOrder(t[1], sk.root_axis_order))
            r.fail("expected a root axis order such as XYZ, got " +
                   (t.size() < 2 ? std::string("nothing") : quoted(t[1])));
        } else if (iequals(k, "position")) {
          sk.root_position = vec3(r, t, 1, "root position");
        } else if (iequals(k, "orientation")) {
          raw_root_orientation = vec3(r, t, 1, "root orientation");
        }
        break;
      case Section::BoneData:
        if (iequals(k, "begin")) {
          if (in_bone) r.fail("'begin' inside the bone block opened at line " + std::to_string(sk.bones.back().line));
          if (sk.bones.size() >= kMaxBones) r.fail("more than " + std::to_string(kMaxBones) + " bones");
          in_bone = true;
          have_name = have_dir = have_len = false;
          raw_axis.setZero();
          sk.bones.emplace_back();
          sk.bones.back().line = r.number();
        } else if (iequals(k, "end")) {
          if (!in_bone) r.fail("'end' without 'begin' in :bonedata");
          AsfBone& b = sk.bones.back();
          if (!have_name) r.fail("the bone block opened at line " + std::to_string(b.line) + " has no name");
          if (!have_dir) r.fail("bone '" + b.name + "' has no direction");
          if (!have_len) r.fail("bone '" + b.name + "' has no length");
          raw_axes.push_back(raw_axis);
          in_bone = false;
        } else if (!in_bone) {
          r.fail("expected 'begin' in :bonedata, got " + quoted(k));
        } else if (iequals(k, "id")) {
          long long id = 0;
          if (t.size() < 2 || !detail::parseLong(t[1], id)) r.fail("expected an integer bone id");
          sk.bones.back().id = static_cast<int>(id);
        } else if (iequals(k, "name")) {
          if (t.size() < 2) r.fail("a bone name is missing");
          const std::string n(t[1]);
          if (iequals(n, "root")) r.fail("a bone cannot be named 'root'");
          if (findBone(n) >= 0) r.fail("duplicate bone name " + quoted(n));
          if (have_name) bone_index.erase(sk.bones.back().name);  // a second name line renames the bone
          sk.bones.back().name = n;
          bone_index[n] = static_cast<int>(sk.bones.size()) - 1;
          have_name = true;
        } else if (iequals(k, "direction")) {
          const Vec3 d = vec3(r, t, 1, "direction");
          if (d.norm() < 1e-12) r.fail("the bone direction is zero");
          sk.bones.back().direction = d.normalized();
          have_dir = true;
        } else if (iequals(k, "length")) {
          if (t.size() < 2) r.fail("the bone length is missing");
          const double l = r.parseNumber(t[1], "the bone length");
          if (l < 0) r.fail("the bone length is negative");
          sk.bones.back().length = l;
          have_len = true;
        } else if (iequals(k, "axis")) {
          raw_axis = vec3(r, t, 1, "axis");
          if (t.size() < 5 || !parseAxisOrder(t[4], sk.bones.back().axis_order))
            r.fail("expected the axis order (such as XYZ) after the 3 axis angles");
        } else if (iequals(k, "dof")) {
          AsfBone& b = sk.bones.back();
          b.dofs.clear();
          bool seen[3] = {false, false, false};
          for (size_t i = 1; i < t.size(); ++i) {
            const std::string_view d = t[i];
            const int a = d.size() == 2 ? axisLetter(d[1]) : -1;
            if (d.size() == 2 && (d[0] == 'r' || d[0] == 'R') && a >= 0) {
              if (seen[a]) r.fail("dof " + quoted(d) + " appears twice");
              seen[a] = true;
              b.dofs.push_back({true, a});
            } else if ((d.size() == 2 && (d[0] == 't' || d[0] == 'T') && a >= 0) || iequals(d, "l")) {
              r.fail("bone dof " + quoted(d) + " (a translation or length channel) is not supported");
            } else {
              r.fail("unknown dof " + quoted(d) + " (expected rx, ry or rz)");
            }
          }
        }
        // limits (and their continuation lines), bodymass, cofmass: not used.
        break;
      case Section::Hierarchy:
        if (iequals(k, "begin")) {
          in_hierarchy = true;
          have_hierarchy = true;
          hierarchy_begin = r.number();
          children.assign(sk.bones.size() + 1, {});
          hierarchy_line.assign(sk.bones.size() + 1, 0);
        } else if (iequals(k, "end")) {
          if (!in_hierarchy) r.fail("'end' without 'begin' in :hierarchy");
          in_hierarchy = false;
        } else if (!in_hierarchy) {
          r.fail("expected 'begin' in :hierarchy, got " + quoted(k));
        } else {
          auto slot = [&](std::string_view n) {
            if (iequals(n, "root")) return 0;
            const int b = findBone(std::string(n));
            if (b < 0) r.fail("unknown bone " + quoted(n) + " in :hierarchy");
            return b + 1;
          };
          const int p = slot(k);
          for (size_t i = 1; i < t.size(); ++i) {
            const int c = slot(t[i]);
            if (c == 0) r.fail("the root cannot be a child");
            if (hierarchy_line[static_cast<size_t>(c)] != 0)
              r.fail("bone " + quoted(t[i]) + " already has a parent (line " +
                     std::to_string(hierarchy_line[static_cast<size_t>(c)]) + ")");
            hierarchy_line[static_cast<size_t>(c)] = r.number();
            children[static_cast<size_t>(p)].push_back(c);
          }
        }
        break;
      case Section::None:
        r.fail("expected a ':' keyword (:version, :units, :root, :bonedata, :hierarchy), got " + quoted(k));
      case Section::Documentation:
      case Section::Other: break;
    }
  }
  if (in_bone) r.fail("the file ends inside the bone block opened at line " + std::to_string(sk.bones.back().line));
  if (in_hierarchy) r.fail("the file ends inside :hierarchy (opened at line " + std::to_string(hierarchy_begin) + ")");
  if (!have_order) r.fail("no :root order line");
  if (!have_hierarchy) r.fail("no :hierarchy section");

  // Depth first from the root, in the order the hierarchy lists children.
  std::vector<int> stack{0};
  std::vector<bool> seen(sk.bones.size() + 1, false);
  while (!stack.empty()) {
    const int s = stack.back();
    stack.pop_back();
    if (seen[static_cast<size_t>(s)]) r.failAt(hierarchy_begin, "the :hierarchy has a cycle");
    seen[static_cast<size_t>(s)] = true;
    if (s > 0) sk.dfs.push_back(s - 1);
    const auto& ch = children[static_cast<size_t>(s)];
    for (auto c = ch.rbegin(); c != ch.rend(); ++c) {
      sk.bones[static_cast<size_t>(*c - 1)].parent = s - 1;
      stack.push_back(*c);
    }
  }
  for (size_t b = 0; b < sk.bones.size(); ++b)
    if (!seen[b + 1])
      r.failAt(sk.bones[b].line, "bone '" + sk.bones[b].name + "' is not connected to the root in :hierarchy");

  const double a = sk.degrees ? kDegToRad : 1.0;
  for (size_t b = 0; b < sk.bones.size(); ++b) sk.bones[b].axis = raw_axes[b] * a;
  sk.root_orientation = raw_root_orientation * a;
  sk.metres_per_unit = 0.0254 / sk.length;
  return sk;
}

AsfSkeleton readAsfString(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  return readAsf(in, source);
}

AsfSkeleton readAsfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MocapError(path, 0, "cannot open the ASF file");
  return readAsf(in, path);
}

namespace {

struct Built {
  SkeletonMotion motion;
  std::vector<int> joint_of_bone;
};

Built build(const AsfSkeleton& sk, const AsfAmcReadOptions& opt) {
  Built out;
  SkeletonMotion& m = out.motion;
  const double mpu = opt.metres_per_unit > 0 ? opt.metres_per_unit : sk.metres_per_unit;
  m.source = sk.source;
  m.rate = opt.rate;
  m.units.metres_per_unit = mpu;
  m.units.length_origin = opt.metres_per_unit > 0 ? "option" : "declared";
  m.units.length_unit = std::abs(mpu - 0.0254 / 0.45) < 1e-12 ? "cmu"
                        : std::abs(mpu - 0.0254) < 1e-12      ? "inch"
                                                              : "x" + std::to_string(mpu);
  m.units.up = UpAxis::Y;
  SkeletonJoint root;
  root.name = "root";
  root.offset = sk.root_position * mpu;
  root.track = 0;
  m.joints.push_back(root);
  m.num_tracks = 1;
  out.joint_of_bone.assign(sk.bones.size(), -1);
  std::vector<std::vector<int>> children(sk.bones.size());
  std::vector<int> top;
  for (int b : sk.dfs) {
    const int p = sk.bones[static_cast<size_t>(b)].parent;
    (p < 0 ? top : children[static_cast<size_t>(p)]).push_back(b);
  }
  // Depth first, so that the joint order is the hierarchy's.
  std::vector<int> stack(top.rbegin(), top.rend());
  while (!stack.empty()) {
    const int b = stack.back();
    stack.pop_back();
    const AsfBone& B = sk.bones[static_cast<size_t>(b)];
    SkeletonJoint j;
    j.name = B.name;
    if (B.parent < 0) {
      j.parent = 0;
    } else {
      const AsfBone& P = sk.bones[static_cast<size_t>(B.parent)];
      j.parent = out.joint_of_bone[static_cast<size_t>(B.parent)];
      j.offset = P.direction * (P.length * mpu);
    }
    out.joint_of_bone[static_cast<size_t>(b)] = static_cast<int>(m.joints.size());
    m.joints.push_back(j);
    const auto& ch = children[static_cast<size_t>(b)];
    if (ch.empty()) {
      SkeletonJoint e;
      e.name = B.name + "_end";
      e.parent = out.joint_of_bone[static_cast<size_t>(b)];
      e.offset = B.direction * (B.length * mpu);
      e.end_site = true;
      m.joints.push_back(e);
    }
    for (auto c = ch.rbegin(); c != ch.rend(); ++c) stack.push_back(*c);
  }
  return out;
}

}  // namespace

SkeletonMotion asfSkeletonMotion(const AsfSkeleton& sk, const AsfAmcReadOptions& opt) { return build(sk, opt).motion; }

SkeletonMotion readAmc(const AsfSkeleton& sk, std::istream& in, const std::string& source,
                       const AsfAmcReadOptions& opt) {
  if (!(opt.rate > 0) || !std::isfinite(opt.rate))
    throw MocapError(source, 0, "the frame rate option must be positive");
  Built built = build(sk, opt);
  SkeletonMotion& m = built.motion;
  m.source = source;
  m.spill = opt.spill;  // a block of frames at a time there (issue 18), else every frame here
  const double mpu = m.units.metres_per_unit;
  LineReader r(in, source);
  bool degrees = sk.degrees;

  const size_t nb = sk.bones.size();
  std::vector<Eigen::Quaterniond> C(nb), Ct(nb);
  for (size_t b = 0; b < nb; ++b) {
    C[b] = fixedAxes(sk.bones[b].axis_order, sk.bones[b].axis);
    Ct[b] = C[b].conjugate();
  }
  const Eigen::Quaterniond O = fixedAxes(sk.root_axis_order, sk.root_orientation);

  std::unordered_map<std::string, size_t> bone_index;  // boneIndex is a linear search
  for (size_t b = 0; b < nb; ++b) bone_index.emplace(sk.bones[b].name, b);
  std::vector<std::vector<double>> values(nb);
  std::vector<long> seen_line(nb + 1, 0);  // index nb = the root
  std::vector<double> root_values;
  long long frame_number = 0, frames_read = 0;
  long frame_line = 0;
  bool in_frame = false;
  std::vector<double> buf;
  const long long frame_bytes = 32LL * static_cast<long long>(m.joints.size() + 1);  // quaternions + root track

  auto finishFrame = [&](bool at_end) {
    if (!in_frame) return;
    auto missing = [&](const std::string& bone) {
      if (at_end)
        r.fail("the file ends inside frame " + std::to_string(frame_number) + " (begun at line " +
               std::to_string(frame_line) + "): no line for bone '" + bone + "'");
      r.failAt(frame_line, "frame " + std::to_string(frame_number) + " has no line for bone '" + bone + "'");
    };
    if (!seen_line[nb]) missing("root");
    for (size_t b = 0; b < nb; ++b)
      if (!sk.bones[b].dofs.empty() && !seen_line[b]) missing(sk.bones[b].name);
    if (frames_read++ >= opt.skip_frames) {
      const int f = m.addFrame();
      const double a = degrees ? kDegToRad : 1.0;
      Eigen::Quaterniond M = Eigen::Quaterniond::Identity();
      Vec3 t = sk.root_position;
      for (size_t k = 0; k < sk.root_order.size(); ++k) {
        const AsfDof& d = sk.root_order[k];
        if (d.rotation)
          M = Eigen::Quaterniond(Eigen::AngleAxisd(root_values[k] * a, Vec3::Unit(d.axis))) * M;
        else
          t(d.axis) += root_values[k];
      }
      m.rotation(f, 0) = (O * M).normalized();
      m.translation(f, 0) = t * mpu;
      for (size_t b = 0; b < nb; ++b) {
        const AsfBone& B = sk.bones[b];
        if (B.dofs.empty()) continue;
        Eigen::Quaterniond Mb = Eigen::Quaterniond::Identity();
        for (size_t k = 0; k < B.dofs.size(); ++k)
          Mb = Eigen::Quaterniond(Eigen::AngleAxisd(values[b][k] * a, Vec3::Unit(B.dofs[k].axis))) * Mb;
        m.rotation(f, built.joint_of_bone[b]) = (C[b] * Mb * Ct[b]).normalized();
      }
    }
    std::fill(seen_line.begin(), seen_line.end(), 0);
    in_frame = false;
  };

  while (r.next()) {
    std::string_view rest = r.line();
    const std::string_view first = nextToken(rest);
    if (first.empty() || first.front() == '#') continue;
    if (first.front() == ':') {
      if (in_frame || frames_read > 0) r.fail("keyword " + quoted(first) + " after the first frame");
      if (iequals(first, ":DEGREES"))
        degrees = true;
      else if (iequals(first, ":RADIANS"))
        degrees = false;
      continue;  // :FULLY-SPECIFIED and others
    }
    long long number = 0;
    if (detail::parseLong(first, number) && nextToken(rest).empty()) {
      finishFrame(false);
      // (frame_number + 1 would overflow at the integer limit: compare without adding)
      if (frames_read > 0 && (frame_number == std::numeric_limits<long long>::max() || number != frame_number + 1))
        r.fail("frame number " + std::to_string(number) + " does not follow " + std::to_string(frame_number));
      if (frames_read >= opt.max_frames)
        r.fail("more than " + std::to_string(opt.max_frames) + " frames (AsfAmcReadOptions::max_frames)");
      if ((frames_read + 1) * frame_bytes > opt.max_motion_bytes)
        r.fail("frame " + std::to_string(number) + ": more than " + std::to_string(opt.max_motion_bytes >> 20) +
               " MiB of motion for " + std::to_string(m.joints.size()) +
               " joints (AsfAmcReadOptions::max_motion_bytes)");
      frame_number = number;
      frame_line = r.number();
      in_frame = true;
      continue;
    }
    if (!in_frame) r.fail("expected a frame number, got " + quoted(first));
    const std::string name(first);
    size_t slot = nb;
    size_t expected = sk.root_order.size();
    if (name != "root") {
      const auto it = bone_index.find(name);
      if (it == bone_index.end())
        r.fail("unknown bone " + quoted(first) + ": the skeleton " + sk.source +
               " has no bone of that name; is it this clip's skeleton? (pass the right one with --asf)");
      slot = it->second;
      expected = sk.bones[slot].dofs.size();
    }
    if (seen_line[slot])
      r.fail("bone '" + name + "' appears twice in frame " + std::to_string(frame_number) + " (line " +
             std::to_string(seen_line[slot]) + ")");
    seen_line[slot] = r.number();
    buf.clear();
    for (std::string_view tk = nextToken(rest); !tk.empty(); tk = nextToken(rest)) {
      if (buf.size() == expected)
        r.fail("bone '" + name + "' has " + std::to_string(expected) + " dofs, the line has more values");
      buf.push_back(r.parseNumber(tk, "value " + std::to_string(buf.size() + 1) + " of bone '" + name + "'"));
    }
    if (buf.size() != expected)
      r.fail("bone '" + name + "' has " + std::to_string(expected) + " dofs in " + sk.source + ", the line has " +
             std::to_string(buf.size()) + " values" + (slot == nb ? "" : " (is it this clip's skeleton? --asf)"));
    if (slot == nb)
      root_values = buf;
    else
      values[slot] = buf;
  }
  finishFrame(true);
  return m;
}

SkeletonMotion readAmcString(const AsfSkeleton& skeleton, const std::string& text, const std::string& source,
                             const AsfAmcReadOptions& options) {
  std::istringstream in(text);
  return readAmc(skeleton, in, source, options);
}

SkeletonMotion readAsfAmcFiles(const std::string& asf_path, const std::string& amc_path,
                               const AsfAmcReadOptions& options) {
  const AsfSkeleton sk = readAsfFile(asf_path);
  std::ifstream in(amc_path, std::ios::binary);
  if (!in) throw MocapError(amc_path, 0, "cannot open the AMC file");
  return readAmc(sk, in, amc_path, options);
}

}  // namespace mrac::formats
