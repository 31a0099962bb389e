#include "mrac/model.hpp"

#include "mrac/argument_checks.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mrac {

namespace detail {
void argumentSizeError(const char* function, const char* argument, long got, long expected) {
  throw std::invalid_argument(std::string(function) + ": " + argument + " has " + std::to_string(got) +
                              " entries, expected " + std::to_string(expected));
}
}  // namespace detail

int Model::frameId(const std::string& n) const {
  for (size_t i = 0; i < frames.size(); ++i)
    if (frames[i].name == n) return static_cast<int>(i);
  return -1;
}

int Model::jointIndex(const std::string& n) const {
  for (int i = 1; i < nb; ++i)
    if (joint_name[i] == n) return i - 1;
  return -1;
}

namespace {
// Triangle inequality of the principal moments (each at most the sum of the other two).
std::string checkTriangle(const Mat3& I) {
  const Eigen::SelfAdjointEigenSolver<Mat3> es(I);
  const Vec3 e = es.eigenvalues();
  const double tol = 1e-9 * std::max(1e-12, e.maxCoeff());
  if (e(0) + e(1) < e(2) - tol) {
    std::ostringstream os;
    os << "inertia violates the triangle inequality (principal moments " << e.transpose() << ")";
    return os.str();
  }
  return {};
}
}  // namespace

std::string checkInertial(const LinkDescription& link) {
  if (!link.has_inertial) return {};
  std::ostringstream os;
  const Mat3& I = link.inertia;
  if (!std::isfinite(link.mass) || link.mass < 0.0 || (link.mass == 0.0 && !I.isZero(0.0))) {
    os << "mass must be positive, got " << link.mass;
    return os.str();
  }
  if (!I.allFinite()) return "inertia has a non-finite entry";
  // mass 0 with zero inertia: a massless frame link; mass > 0 with zero inertia: a point mass.
  // Both occur in real URDFs (sensor frames) and are valid.
  if (I.isZero(0.0)) return {};
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + I.cwiseAbs().maxCoeff()))
    return "inertia is not symmetric";
  const Eigen::SelfAdjointEigenSolver<Mat3> es(I);
  const Vec3 e = es.eigenvalues();
  if (e.minCoeff() <= 0.0) {
    os << "inertia is not positive definite (principal moments " << e.transpose() << ")";
    return os.str();
  }
  return {};
}

namespace {

// A rotation R (columns: the body axes in the joint frame) with R e_z = axis; exact for ±x, ±y, ±z.
Mat3 frameWithZAlong(const Vec3& axis) {
  const Vec3 z = axis;
  int k = 0;
  z.cwiseAbs().minCoeff(&k);
  Vec3 helper = Vec3::Zero();
  helper(k) = 1.0;
  Vec3 x = helper - helper.dot(z) * z;
  x.normalize();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

[[noreturn]] void fail(const ModelDescription& d, const std::string& what) {
  throw ModelError((d.source.empty() ? std::string("model") : d.source) + ": " + what);
}

}  // namespace

Model compileModel(const ModelDescription& desc) {
  std::map<std::string, int> link_index;
  for (size_t i = 0; i < desc.links.size(); ++i) {
    const auto& l = desc.links[i];
    if (l.name.empty()) fail(desc, "a link has no name");
    if (!link_index.emplace(l.name, static_cast<int>(i)).second) fail(desc, "link '" + l.name + "' is defined twice");
    const std::string bad = checkInertial(l);
    if (!bad.empty()) fail(desc, "link '" + l.name + "': " + bad);
  }
  if (desc.links.empty()) fail(desc, "the model has no links");

  std::map<std::string, int> parent_joint;  // child link → joint index
  std::map<std::string, std::vector<int>> child_joints;
  std::map<std::string, int> joint_names;
  for (size_t j = 0; j < desc.joints.size(); ++j) {
    const auto& jd = desc.joints[j];
    const std::string where = "joint '" + jd.name + "'";
    if (!joint_names.emplace(jd.name, static_cast<int>(j)).second) fail(desc, where + " is defined twice");
    if (!link_index.count(jd.parent)) fail(desc, where + ": parent link '" + jd.parent + "' does not exist");
    if (!link_index.count(jd.child)) fail(desc, where + ": child link '" + jd.child + "' does not exist");
    if (jd.parent == jd.child) fail(desc, where + ": parent and child are the same link");
    if (!parent_joint.emplace(jd.child, static_cast<int>(j)).second)
      fail(desc, "link '" + jd.child + "' has two parent joints ('" + desc.joints[parent_joint[jd.child]].name +
                     "' and '" + jd.name + "'): the model is not a tree");
    child_joints[jd.parent].push_back(static_cast<int>(j));
    if (jd.type != JointType::Fixed && jd.type != JointType::Floating) {
      if (!jd.axis.allFinite() || jd.axis.norm() < 1e-9) fail(desc, where + ": axis is zero or not finite");
    }
    if (jd.has_limits &&
        (std::isnan(jd.lower) || std::isnan(jd.upper) || std::isnan(jd.velocity) || std::isnan(jd.effort)))
      fail(desc, where + ": a limit is not a number");
    if (jd.has_limits && jd.type != JointType::Continuous && jd.type != JointType::Fixed && jd.lower > jd.upper)
      fail(desc, where + ": lower limit is above the upper limit");
    if (!jd.origin.p.allFinite() || !jd.origin.R.allFinite()) fail(desc, where + ": origin is not finite");
  }

  // The URDF root: the link without a parent joint.
  std::vector<std::string> roots;
  for (const auto& l : desc.links)
    if (!parent_joint.count(l.name)) roots.push_back(l.name);
  if (roots.empty()) fail(desc, "every link has a parent joint: the joints form a cycle");
  if (roots.size() > 1)
    fail(desc, "the links do not form one tree: '" + roots[0] + "' and '" + roots[1] + "' are both roots");

  // The floating base. If it is below the URDF root, the links above it must be massless and joined
  // by fixed or floating joints (a "world" link): they are dropped.
  std::string base = desc.root.empty() ? roots[0] : desc.root;
  if (!link_index.count(base)) fail(desc, "base link '" + base + "' does not exist");
  for (std::string l = base; parent_joint.count(l);) {
    const auto& jd = desc.joints[parent_joint[l]];
    const auto& pl = desc.links[link_index[jd.parent]];
    if ((jd.type != JointType::Fixed && jd.type != JointType::Floating) || (pl.has_inertial && pl.mass > 0))
      fail(desc, "base link '" + base + "' is not the root of the tree (link '" + jd.parent +
                     "' above it has mass or a moving joint '" + jd.name + "')");
    l = jd.parent;
  }

  Model m;
  m.name = desc.name;
  m.source = desc.source;

  // Depth-first traversal from the base.
  std::vector<bool> visited(desc.links.size(), false);
  auto addFrame = [&](const std::string& name, int body, const Pose& X) { m.frames.push_back(Frame{name, body, X}); };
  // body: the moving body currently carrying; X_BL: link frame in the body frame.
  std::function<void(const std::string&, int, const Pose&)> visit = [&](const std::string& link, int body,
                                                                        const Pose& X_BL) {
    const int li = link_index[link];
    if (visited[li]) fail(desc, "link '" + link + "' is reached twice: the model is not a tree");
    visited[li] = true;
    addFrame(link, body, X_BL);
    const auto& ld = desc.links[li];
    if (ld.has_inertial) {
      const Pose X_BI = X_BL * ld.inertial_origin;
      const Inertia I = Inertia::fromMassComInertia(ld.mass, X_BI.p, X_BI.R * ld.inertia * X_BI.R.transpose());
      m.inertia[body] = m.inertia[body] + I;
    }
    auto it = child_joints.find(link);
    if (it == child_joints.end()) return;
    for (int j : it->second) {
      const auto& jd = desc.joints[j];
      const Pose X_BJ = X_BL * jd.origin;  // the child link frame at q = 0, in the body frame
      if (jd.type == JointType::Fixed) {
        visit(jd.child, body, X_BJ);
        continue;
      }
      if (jd.type == JointType::Floating)
        fail(desc, "joint '" + jd.name + "': a floating joint is only allowed above the base link");
      const Vec3 axis = jd.axis.normalized();
      const Mat3 Ra = frameWithZAlong(axis);  // child body frame = joint frame rotated by Ra
      const int nbody = m.nb++;
      m.parent.push_back(body);
      m.joint_type.push_back(jd.type);
      m.X_tree.push_back(Transform::fromPose(Pose(X_BJ.R * Ra, X_BJ.p)));
      m.inertia.emplace_back();
      m.body_name.push_back(jd.child);
      m.joint_name.push_back(jd.name);
      const bool bounded = jd.type != JointType::Continuous;
      m.bounded.push_back(bounded && jd.has_limits);
      m.lower.push_back(bounded && jd.has_limits ? jd.lower : -INFINITY);
      m.upper.push_back(bounded && jd.has_limits ? jd.upper : INFINITY);
      m.velocity_limit.push_back(jd.velocity > 0 ? jd.velocity : INFINITY);
      m.effort_limit.push_back(jd.effort > 0 ? jd.effort : INFINITY);
      visit(jd.child, nbody, Pose(Ra.transpose(), Vec3::Zero()));
    }
  };

  m.nb = 1;
  m.parent.push_back(-1);
  m.joint_type.push_back(JointType::Floating);
  m.X_tree.emplace_back();
  m.inertia.emplace_back();
  m.body_name.push_back(base);
  m.joint_name.push_back("root");
  visit(base, 0, Pose::Identity());

  // Links above the base (dropped "world" links) are not frames of the model.
  for (size_t i = 0; i < desc.links.size(); ++i) {
    if (visited[i]) continue;
    bool above = false;
    for (std::string l = base; parent_joint.count(l);) {
      l = desc.joints[parent_joint[l]].parent;
      if (l == desc.links[i].name) above = true;
    }
    if (!above) fail(desc, "link '" + desc.links[i].name + "' is not connected to the base");
  }

  m.nj = m.nb - 1;
  m.nq = 7 + m.nj;
  m.nv = 6 + m.nj;
  for (int i = 0; i < m.nb; ++i) {
    m.idx_q.push_back(i == 0 ? 0 : 6 + i);
    m.idx_v.push_back(i == 0 ? 0 : 5 + i);
  }
  m.subtree_end.assign(m.nb, 0);
  for (int i = m.nb - 1; i >= 0; --i) {
    if (m.subtree_end[i] == 0) m.subtree_end[i] = i + 1;
    if (m.parent[i] >= 0) m.subtree_end[m.parent[i]] = std::max(m.subtree_end[m.parent[i]], m.subtree_end[i]);
  }
  for (int i = 0; i < m.nb; ++i) {
    // Physical consistency is checked on the rigid bodies the algorithms see (links merged):
    // real URDFs carry point masses and slightly inconsistent sensor links that merge into valid bodies.
    const std::string bad = m.inertia[i].m > 0 ? checkTriangle(m.inertia[i].inertiaAboutCom()) : std::string();
    if (!bad.empty()) fail(desc, "link '" + m.body_name[i] + "' (with the links fixed to it): " + bad);
    m.inertia_matrix.push_back(m.inertia[i].matrix());
    m.total_mass += m.inertia[i].m;
  }
  if (m.total_mass <= 0) fail(desc, "the model has no mass");
  for (int i = 1; i < m.nb; ++i) {
    // A moving body with no mass and no massive descendants makes the mass matrix singular.
    double sub = 0;
    for (int k = i; k < m.subtree_end[i]; ++k) sub += m.inertia[k].m;
    if (sub <= 0)
      fail(desc, "joint '" + m.joint_name[i] + "' moves link '" + m.body_name[i] + "', which carries no mass");
  }

  for (const auto& jd : desc.joints) {
    const int j = m.jointIndex(jd.name);
    if (j >= 0) m.source_joint_order.push_back(j);
  }

  // Extra frames (their parents may be links or frames defined before them).
  for (const auto& fd : desc.frames) {
    if (m.frameId(fd.name) >= 0) fail(desc, "frame '" + fd.name + "' is defined twice");
    const int p = m.frameId(fd.parent);
    if (p < 0) fail(desc, "frame '" + fd.name + "': parent '" + fd.parent + "' is not a link or frame of the model");
    m.frames.push_back(Frame{fd.name, m.frames[p].body, m.frames[p].placement * fd.placement});
  }
  return m;
}

}  // namespace mrac
