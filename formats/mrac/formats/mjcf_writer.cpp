#include "mrac/formats/mjcf_writer.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <sstream>

namespace mrac::formats {

namespace {

[[noreturn]] void fail(const ModelDescription& d, const std::string& what) {
  throw ModelError((d.source.empty() ? std::string("model") : d.source) + ": MJCF: " + what);
}

// Shortest text that reads back as the same double.
std::string num(double x) {
  if (x == 0.0) return "0";
  char buf[32];
  for (int prec = 15; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string quat(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

// XML attribute text (names come from URDFs).
std::string esc(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Pose placement: the body's pos/quat attributes (omitted when identity).
std::string placement(const Pose& X) {
  std::string s;
  if (!X.p.isZero(0.0)) s += " pos=\"" + vec(X.p) + "\"";
  if (!X.R.isIdentity(0.0)) s += " quat=\"" + quat(X.R) + "\"";
  return s;
}

// A link's mass properties in the link frame, about its centre of mass.
struct Lump {
  double m = 0.0;
  Vec3 c = Vec3::Zero();
  Mat3 Ic = Mat3::Zero();
};

Lump lumpOf(const LinkDescription& l) {
  Lump L;
  if (!l.has_inertial || !(l.mass > 0)) return L;
  L.m = l.mass;
  L.c = l.inertial_origin.p;
  L.Ic = l.inertial_origin.R * l.inertia * l.inertial_origin.R.transpose();
  return L;
}

// a + b placed at X_AB in a's frame, about the joint centre of mass.
Lump combine(const Lump& a, const Lump& b, const Pose& X_AB) {
  Lump s;
  s.m = a.m + b.m;
  if (s.m <= 0) return s;
  const Vec3 cb = X_AB.act(b.c);
  s.c = (a.m * a.c + b.m * cb) / s.m;
  const Vec3 da = a.c - s.c, db = cb - s.c;
  s.Ic = a.Ic + a.m * skew(da) * skew(da).transpose() + X_AB.R * b.Ic * X_AB.R.transpose() +
         b.m * skew(db) * skew(db).transpose();
  s.Ic = 0.5 * (s.Ic + s.Ic.transpose()).eval();
  return s;
}

// Principal moments (ascending) and axes (a proper rotation) of a symmetric inertia, in double
// precision: written as diaginertia + quat, because MuJoCo 2.2.2's own diagonalisation of
// fullinertia is only good to ~1e-7 relative.
void principal(const Mat3& Ic, Vec3& moments, Mat3& axes) {
  const Eigen::SelfAdjointEigenSolver<Mat3> es(Ic);
  moments = es.eigenvalues();
  axes = es.eigenvectors();
  if (axes.determinant() < 0) axes.col(0) *= -1.0;
}

bool isDiagonal(const Mat3& I) { return I(0, 1) == 0 && I(0, 2) == 0 && I(1, 2) == 0; }

// What MuJoCo's compiler accepts for a body: non-negative principal moments with A + B >= C
// (the moments as written: the diagonal, or the eigenvalues).
bool mujocoAccepts(const Lump& L) {
  if (L.m <= 0) return true;  // written without <inertial>
  Vec3 e = L.Ic.diagonal();
  Mat3 V;
  if (!isDiagonal(L.Ic)) principal(L.Ic, e, V);
  std::sort(e.data(), e.data() + 3);
  return e(0) >= 0 && e(0) + e(1) >= e(2);
}

}  // namespace

ModelDescription configuredDescription(ModelDescription urdf, const RobotConfig& config) {
  for (const auto& f : config.extra_frames) urdf.frames.push_back(f);
  if (!config.base_link.empty()) urdf.root = config.base_link;
  if (!config.name.empty()) urdf.name = config.name;
  return urdf;
}

std::vector<MjcfSole> mjcfSoles(const RobotConfig& config) {
  std::vector<MjcfSole> soles;
  for (const auto& f : config.feet) soles.push_back(MjcfSole{f.sole_frame, f.sole_polygon});
  return soles;
}

std::string writeMjcf(const ModelDescription& desc, const MjcfOptions& opt) {
  std::map<std::string, int> link_index, parent_joint;
  std::map<std::string, std::vector<int>> child_joints;
  for (size_t i = 0; i < desc.links.size(); ++i)
    if (!link_index.emplace(desc.links[i].name, static_cast<int>(i)).second)
      fail(desc, "link '" + desc.links[i].name + "' is defined twice");
  for (size_t j = 0; j < desc.joints.size(); ++j) {
    const auto& jd = desc.joints[j];
    if (!link_index.count(jd.parent) || !link_index.count(jd.child))
      fail(desc, "joint '" + jd.name + "' connects a link that does not exist");
    if (!parent_joint.emplace(jd.child, static_cast<int>(j)).second)
      fail(desc, "link '" + jd.child + "' has two parent joints: the model is not a tree");
    child_joints[jd.parent].push_back(static_cast<int>(j));
  }
  std::string base = desc.root;
  if (base.empty()) {
    for (const auto& l : desc.links)
      if (!parent_joint.count(l.name)) {
        if (!base.empty()) fail(desc, "the links do not form one tree ('" + base + "' and '" + l.name + "')");
        base = l.name;
      }
  }
  if (!link_index.count(base)) fail(desc, "base link '" + base + "' does not exist");

  // The base's subtree in depth-first order, each link with the joint that carries it.
  std::vector<std::pair<int, const JointDescription*>> order;
  {
    std::vector<bool> seen(desc.links.size(), false);
    std::function<void(const std::string&, const JointDescription*)> visit = [&](const std::string& link,
                                                                                 const JointDescription* jd) {
      const int li = link_index[link];
      if (seen[li]) fail(desc, "link '" + link + "' is reached twice: the model is not a tree");
      seen[li] = true;
      order.emplace_back(li, jd);
      if (jd && jd->type == JointType::Floating)
        fail(desc, "joint '" + jd->name + "': floating joints are only allowed above the base");
      auto it = child_joints.find(link);
      if (it != child_joints.end())
        for (int j : it->second) visit(desc.joints[j].child, &desc.joints[j]);
    };
    visit(base, nullptr);
  }
  // Mass properties per link. A link on a fixed joint whose own inertia MuJoCo would reject (real
  // URDFs carry links that break the triangle inequality alone) is lumped into its parent link: both
  // are in the same rigid body (a MuJoCo weld group), so the dynamics are unchanged.
  std::vector<Lump> lump(desc.links.size());
  for (const auto& [li, jd] : order) lump[li] = lumpOf(desc.links[li]);
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const auto& [li, jd] = *it;
    if (mujocoAccepts(lump[li])) continue;
    if (!jd || jd->type != JointType::Fixed)
      fail(desc, "link '" + desc.links[li].name +
                     "': its inertia breaks the triangle inequality and it moves on its own joint");
    const int pi = link_index[jd->parent];
    lump[pi] = combine(lump[pi], lump[li], jd->origin);
    lump[li] = Lump();
  }
  // MuJoCo rejects a moving body whose weld group (the body and the links fixed to it) has no mass
  // or no rotational inertia; compileModel accepts one whose mass is further down the chain.
  {
    std::vector<Lump> group = lump;
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
      const auto& [li, jd] = *it;
      if (jd && jd->type == JointType::Fixed) {
        const int pi = link_index[jd->parent];
        group[pi] = combine(group[pi], group[li], jd->origin);
        continue;
      }
      Vec3 e = Vec3::Zero();
      Mat3 V;
      if (group[li].m > 0) principal(group[li].Ic, e, V);
      if (!(group[li].m > 0) || !(e.minCoeff() > 0))
        fail(desc, "link '" + desc.links[li].name + "' moves" + (jd ? " on joint '" + jd->name + "'" : std::string()) +
                       " but it and the links fixed to it have no mass or no rotational inertia (MuJoCo rejects it)");
    }
  }

  // Extra frames → (link, placement in the link), resolved through chains of frames; written as sites.
  std::map<std::string, std::pair<std::string, Pose>> frame_in_link;
  auto resolve = [&](const std::string& name, std::string& link, Pose& X_LF) {
    if (link_index.count(name)) {
      link = name;
      X_LF = Pose::Identity();
      return true;
    }
    auto it = frame_in_link.find(name);
    if (it == frame_in_link.end()) return false;
    link = it->second.first;
    X_LF = it->second.second;
    return true;
  };
  std::map<std::string, std::vector<std::string>> sites;  // link → site elements
  for (const auto& fd : desc.frames) {
    std::string link;
    Pose X_LP;
    if (!resolve(fd.parent, link, X_LP))
      fail(desc, "frame '" + fd.name + "': parent '" + fd.parent + "' is not a link or an earlier frame");
    const Pose X_LF = X_LP * fd.placement;
    frame_in_link[fd.name] = {link, X_LF};
    sites[link].push_back("<site name=\"" + esc(fd.name) + "\"" + placement(X_LF) + " size=\"0.005\"/>");
  }
  // Soles: one small sphere per polygon vertex ("<sole frame>_corner<k>"), its lowest point on the
  // vertex in the sole plane, so a flat foot touches the floor exactly at the sole polygon's corners.
  std::map<std::string, std::vector<std::string>> geoms;  // link → geom elements
  for (const MjcfSole& s : opt.soles) {
    std::string link;
    Pose X_LS;
    if (!resolve(s.frame, link, X_LS)) fail(desc, "sole frame '" + s.frame + "' is not a link or a frame");
    if (s.polygon.size() < 3) fail(desc, "sole '" + s.frame + "' needs at least 3 polygon vertices");
    const double r = opt.sole_corner_radius;
    for (size_t k = 0; k < s.polygon.size(); ++k) {
      const Vec3 c_L = X_LS.act(Vec3(s.polygon[k].x(), s.polygon[k].y(), r));
      geoms[link].push_back("<geom name=\"" + esc(verify::soleCornerGeom(s.frame, static_cast<int>(k))) +
                            "\" type=\"sphere\" size=\"" + num(r) + "\" pos=\"" + vec(c_L) +
                            "\" contype=\"1\" conaffinity=\"1\" condim=\"3\"/>");
    }
  }

  std::ostringstream x;
  x << "<mujoco model=\"" << esc(opt.model_name.empty() ? desc.name : opt.model_name) << "\">\n";
  x << "  <!-- written by mrac from " << esc(desc.source) << " -->\n";
  x << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" fusestatic=\""
    << (opt.fuse_fixed_links ? "true" : "false")
    << "\" boundmass=\"0\" boundinertia=\"0\" balanceinertia=\"false\" settotalmass=\"-1\"/>\n";
  x << "  <option timestep=\"" << num(opt.timestep) << "\" integrator=\"" << opt.integrator
    << "\" gravity=\"0 0 -9.81\">\n";
  x << "    <flag contact=\"" << (opt.floor || !opt.soles.empty() ? "enable" : "disable") << "\""
    << " limit=\"" << (opt.joint_limits ? "enable" : "disable") << "\"/>\n";
  x << "  </option>\n";
  x << "  <default>\n";
  x << "    <joint armature=\"0\" damping=\"0\" frictionloss=\"0\" stiffness=\"0\" limited=\"false\"/>\n";
  x << "    <geom contype=\"0\" conaffinity=\"0\"/>\n";
  x << "  </default>\n";
  x << "  <worldbody>\n";
  if (opt.floor)
    x << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" contype=\"1\" conaffinity=\"1\" condim=\"3\"/>\n";

  std::function<std::string(const std::string&, const JointDescription*, const Pose&, int)> body =
      [&](const std::string& link, const JointDescription* jd, const Pose& X_PL, int depth) {
        const std::string ind(2 * depth, ' ');
        std::ostringstream b;  // the body's content
        if (!jd) {
          b << ind << "  <freejoint name=\"root\"/>\n";
        } else if (jd->type != JointType::Fixed) {
          const bool slide = jd->type == JointType::Prismatic;
          b << ind << "  <joint name=\"" << esc(jd->name) << "\" type=\"" << (slide ? "slide" : "hinge")
            << "\" pos=\"0 0 0\" axis=\"" << vec(jd->axis.normalized()) << "\"";
          if (opt.joint_limits && jd->type != JointType::Continuous && jd->has_limits)
            b << " limited=\"true\" range=\"" << num(jd->lower) << " " << num(jd->upper) << "\"";
          b << "/>\n";
        }
        const Lump& L = lump[link_index[link]];
        if (L.m > 0) {
          b << ind << "  <inertial pos=\"" << vec(L.c) << "\" mass=\"" << num(L.m) << "\"";
          if (isDiagonal(L.Ic)) {  // as written (a point mass: 0 0 0)
            b << " diaginertia=\"" << vec(L.Ic.diagonal()) << "\"/>\n";
          } else {
            Vec3 e;
            Mat3 V;
            principal(L.Ic, e, V);
            b << placement(Pose(V, Vec3::Zero())) << " diaginertia=\"" << vec(e) << "\"/>\n";
          }
        }
        for (const auto& s : sites[link]) b << ind << "  " << s << "\n";
        for (const auto& g : geoms[link]) b << ind << "  " << g << "\n";
        auto it = child_joints.find(link);
        if (it != child_joints.end())
          for (int j : it->second) b << body(desc.joints[j].child, &desc.joints[j], desc.joints[j].origin, depth + 1);
        const std::string head = ind + "<body name=\"" + esc(link) + "\"" + placement(X_PL);
        const std::string content = b.str();
        return content.empty() ? head + "/>\n" : head + ">\n" + content + ind + "</body>\n";
      };
  x << body(base, nullptr, Pose::Identity(), 2);
  x << "  </worldbody>\n";
  x << "</mujoco>\n";
  return x.str();
}

}  // namespace mrac::formats
