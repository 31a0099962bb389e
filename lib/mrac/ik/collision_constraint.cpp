#include "mrac/ik/collision_constraint.hpp"

namespace mrac::ik {

CapsuleDistance capsulePairClearance(const Robot& robot, const Data& data, int pair) {
  const ResolvedCapsule& A = robot.capsules[robot.capsule_pairs[pair].first];
  const ResolvedCapsule& B = robot.capsules[robot.capsule_pairs[pair].second];
  const Pose& XA = data.oMi[A.body];
  const Pose& XB = data.oMi[B.body];
  return capsuleDistance(XA.act(A.p0_B), XA.act(A.p1_B), A.radius, XB.act(B.p0_B), XB.act(B.p1_B), B.radius);
}

CapsuleDistance capsulePairGradient(const Robot& robot, const Data& data, int pair,
                                    const std::vector<int>& column_of_body,
                                    Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> G) {
  const Model& m = robot.model;
  const CapsuleDistance cd = capsulePairClearance(robot, data, pair);
  G.setZero();
  for (int side = 0; side < 2; ++side) {
    const int body =
        robot.capsules[side == 0 ? robot.capsule_pairs[pair].first : robot.capsule_pairs[pair].second].body;
    const Vec3& c = side == 0 ? cd.cp : cd.cq;
    const double sign = side == 0 ? 1.0 : -1.0;
    for (int b = body; b > 0; b = m.parent[b]) {
      const int col = column_of_body[b];
      if (col < 0) continue;
      const Vec3 z = data.oMi[b].R.col(2);
      const Vec3 v = m.joint_type[b] == JointType::Prismatic ? z : Vec3(z.cross(c - data.oMi[b].p));
      G(col) += sign * cd.normal.dot(v);
    }
  }
  return cd;
}

}  // namespace mrac::ik
