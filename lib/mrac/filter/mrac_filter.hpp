// The MRAC dynamic filter (paper §IV-VI, method.md §2-§5): a time-local streaming filter.
//
// Each step takes one control step of reference (the whole-body q, q̇, q̈ from the IK: upper-body
// joints and the desired torso motion; the reference legs are not used, the legs follow the torso
// with the feet fixed) and returns one step of balanced output. It never looks ahead.
//
//   1. upper body: q̈_UB = q̈_UB,d + K_v ė + K_p e                                   (21-23)
//   2. torso:      ẍ_t,m = ẍ_t,d + Δ̈;  a_t from ẍ_t = ẍ_t,m + K_v (ẋ_t,m − ẋ_t) + K_p e_t   (14-16)
//   3. legs:       J_k q̈_k = a_k − J_base,k a_t − J̇_k q̇   (a_k: fixed-foot drift correction)  (19-20)
//   4. computed ZMP of α (Algorithm 1); outside the shrunk support → acceleration modification:
//      p_zmp,m = projection, f_net,m from (24, 25), Δf_t (26), Δa_t = I⁻¹ Δf_t (27, paper) or the
//      exact affine map (legs following), iterated; Δ̈ += E Δa_t (28, 29)
//   5. otherwise, while Δ ≠ 0 and the reference ZMP is inside: synchronisation Δ̈ = ±ẍ_s (30), per axis of
//      the stance frame (the feet's yaw); while the reference ZMP is still outside, Δ̈ = 0
//   5b. beyond the paper: the vertical moment of the ground wrench kept within what friction lets the
//      support carry (yaw_friction.hpp): a pure couple Δf_t, its Δa_t by the same map as in 4
//   6. force distribution (31-41), torques τ = ID(q, q̇, α, f_R, f_L), f_t residual
//   7. integrate Δ and the robot state (or take a measured state from outside: setState)
// Δ = x_t,m − x_t,d is kept as [rotation vector; position] in world coordinates.
#pragma once

#include <memory>

#include "mrac/data.hpp"
#include "mrac/filter/force_distribution.hpp"
#include "mrac/filter/support_region.hpp"
#include "mrac/filter/torso_motion.hpp"
#include "mrac/filter/yaw_friction.hpp"
#include "mrac/robot.hpp"
#include "mrac/zmp.hpp"

namespace mrac {

class GeneralDistributor;  // Ipopt-backed general solution (force_distribution_optimal.hpp)

enum class ModificationMode { Paper, Exact };
enum class DistributionMode { Auto, Geometric, Optimised };
enum class FilterMode { Tracking = 0, Modifying = 1, Synchronising = 2 };
/// When the synchronisation (eq. 30) may act: the paper's rule, once the reference ZMP is back inside
/// the shrunk support (Δ̈ = 0 until then), or whenever Δ ≠ 0 (guarded by the scaling that keeps the
/// commanded ZMP inside). docs/filter.md has the measurements behind the default.
enum class SyncStart { ReferenceInside, Always };
const char* filterModeName(FilterMode m);

struct FilterOptions {
  double dt = 1.0 / 200.0;
  double support_margin = 0.015;  // inward safety margin of the support region [m]
  double min_normal_force = kMinNormalForce;  // [N] below: flight status
  ModificationMode modification = ModificationMode::Exact;
  int max_modification_iterations = 8;
  DistributionMode distribution = DistributionMode::Auto;
  // Stepping: in double support with the feet not side by side, always the general (Ipopt) split, not
  // only where the geometric one clamps (docs/stepping.md).
  bool optimise_staggered = false;
  // Stepping: the least share of the load on each of two standing feet (keepMinimumShare; 0: the paper's
  // split, which leaves a foot unloaded when the ZMP is on the other sole).
  double min_foot_share = 0;
  int optimiser_max_iterations = 200;  // Ipopt's limit; on failure the step falls back to the geometric
                                       // split with status optimiser_failed (tests force it with 0)
  Vec6 sync_accel =
      (Vec6() << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0).finished();  // ẍ_s [rad/s², m/s²], per axis of the
                                                            // stance frame (x along the feet's heading, y left, z up)
  // With the yaw limit (friction > 0): the yaw component's ẍ_s [rad/s²]. The limit keeps the ground's
  // vertical moment within what friction carries, the synchronisation's included (limitYawMoment clamps
  // it), so the yaw may come back faster than sync_accel(2): a torso the limit set turning at 2 rad/s
  // stops within 0.4 rad at 5 rad/s², within 2 rad at 1 rad/s² (beyond the rotation guard: CMU 131_04 on
  // ASIMO and the G1, 13_26 on H1 lost balance). 10 rad/s² asked TALOS's arm 102 % of its torque limit
  // on CMU 02_01 (docs/filter.md "The yaw moment").
  double yaw_sync_accel = 5.0;
  SyncStart sync_start = SyncStart::ReferenceInside;
  double sync_tolerance = 1e-12;  // [m, rad] Δ_j is done when |Δx_j| and |Δẋ_j| dt are below this (the
                                  // bang-bang lands exactly; only roundoff is left to snap)
  double foot_kp = 400.0, foot_kv = 40.0;  // drift correction of the fixed feet
  double leg_damping = 1e-6;  // damped pseudo-inverse for legs with fewer than 6 DoF
  bool contact[2] = {true, true};  // right, left in contact
  // Guards: beyond these the reference cannot be balanced by moving the torso; the filter stops
  // (status `lost`) instead of diverging.
  double max_torso_offset = 0.15;  // |Δ position| [m]
  double max_torso_rotation = 0.5;  // |Δ rotation| [rad]
  double max_tracking_error = 0.10;  // torso position error to the modified motion [m]
  double leg_rcond = 1e-3;  // below: the leg Jacobian is near singular, damped solve
  // Also the torques of the unfiltered reference, τ_ref = ID(q_ref, q̇_ref, q̈_ref, f_R, f_L) with its
  // net ground wrench split geometrically (clamped to the soles when its ZMP is outside): what a
  // computed-torque controller would command for the reference (replayed by `mrac verify`).
  bool reference_torques = false;
  // Beyond the paper (yaw_friction.hpp; docs/filter.md "The yaw moment"; the CLI's default --yaw-limit on
  // sets 0.7): the friction coefficient μ of the floor; the vertical moment of the output's ground wrench
  // is kept within what the two soles' inscribed rectangles carry (a pyramid of μ/√2) and shared between
  // the feet within each one's. 0: not limited (the paper, this struct's default).
  double friction = 0.0;
};

/// Checks the options against the robot; throws std::invalid_argument naming the option: dt, the
/// margins and limits non-negative and finite, ẍ_s positive, and a support margin below half the
/// smallest width of each sole (a larger one would shrink the support to a point: every step would
/// look outside and the report would blame the motion). Called by the MracFilter constructor.
void validateFilterOptions(const Robot& robot, const FilterOptions& options);

struct FilterStep {
  VecX q, v, a, tau;  // balanced whole-body state, α, torques (nq, nv, nv, nv)
  VecX tau_reference;  // FilterOptions::reference_torques: the reference's torques (nv)
  double f_t_norm = 0.0;  // ‖f_t‖ residual of the final inverse dynamics [N, N·m]
  ZmpResult zmp_reference;  // ZMP of the reference motion (as the IK produced it)
  ZmpResult zmp_commanded;  // ZMP of the RAC command before modification
  ZmpResult zmp_output;  // ZMP of the output motion
  double reference_distance = 0.0;  // signed distance of the reference ZMP to the shrunk support (< 0 inside)
  double output_distance = 0.0;  // same for the output ZMP
  double residual_paper = 0.0;  // ‖ZMP after one paper step − p_zmp,m‖ when modifying
  double residual_exact = 0.0;  // ‖ZMP after the exact step − p_zmp,m‖ when modifying
  int modification_iterations = 0;
  double yaw_moment = 0.0;  // n_z of the output's ground wrench about its ZMP [N·m], after the limit
  YawInterval yaw_interval;  // what friction carries at that ZMP and force (lo > hi: nothing)
  bool yaw_limited = false;  // the torso's acceleration was changed to bring n_z into yaw_interval
  Distribution distribution;
  TorsoMotion torso_desired, torso_modified;
  Vec6 delta = Vec6::Zero();  // Δ = x_t,m − x_t,d [rotation vector; position], the preview included
  Vec3 preview = Vec3::Zero();  // the torso preview's part of Δ's position (setTorsoPreview)
  Vec6 sync_acceleration = Vec6::Zero();  // the synchronising Δ̈ of this step (world; after the scaling that
                                          // keeps the ZMP inside); 0 while the reference ZMP is outside
  FilterMode mode = FilterMode::Tracking;
  bool flight = false;
  bool legs_damped = false;  // a leg Jacobian was near singular (damped solve, feet may slip)
  bool lost = false;  // the filter gave up at this step (see lost_reason); state frozen
  const char* lost_reason = "";
  ConvexPolygon support, support_shrunk;
};

class MracFilter {
 public:
  MracFilter(const Robot& robot, const FilterOptions& options);
  ~MracFilter();

  /// Starts from a state (the first reference frame); the feet are fixed where they are now.
  void reset(const Eigen::Ref<const VecX>& q0, const Eigen::Ref<const VecX>& v0);
  /// Replaces the integrated state by a measured one (closing the loop with a simulator).
  void setState(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& v);
  /// One control step. The returned reference stays valid until the next call. Once lost, the state is
  /// frozen (q, v and the output as at the lost step, `lost` set), but each call still computes the
  /// reference's ZMP, its distance to the support and (reference_torques) its torques: what the motion
  /// asks for past the point where balance was lost.
  const FilterStep& step(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& v_ref,
                         const Eigen::Ref<const VecX>& a_ref);
  /// The torso preview of the next step (zmp_preview.hpp; world, horizontal position, velocity and
  /// acceleration): the torso tracks the reference's plus this offset, the modification Δ on top of
  /// both. Kept until set again; zero after construction and reset().
  void setTorsoPreview(const Vec3& p, const Vec3& v, const Vec3& a);
  /// Stepping (issue 12, docs/stepping.md): the feet of the next step. stance[k]: whether foot k stands
  /// (the support is the hull of the standing soles, shrunk by the margin; single support: the stance
  /// sole alone); sole[k], twist[k] = [ω; ṗ], acceleration[k] = [ω̇; p̈] (world): where its sole is to
  /// be, the legs' drift correction tracking it (a standing sole: its foothold at rest; a swinging one:
  /// its planned swing). Kept until set again; reset() fixes both feet where they are, at rest, in
  /// contact as the options say. No foot standing: the step is lost ("flight"). No allocation.
  void setFeet(const bool stance[2], const Pose sole[2], const Vec6 twist[2], const Vec6 acceleration[2]);

  const FilterOptions& options() const { return opt_; }
  bool lost() const { return lost_; }
  const ConvexPolygon& support() const { return support_; }
  /// Each sole's inscribed rectangle in its own frame, the contacts of the yaw bound (twoFootYawInterval).
  const SupportRectangle& footRectangle(int side) const { return foot_rect_[side]; }
  const ConvexPolygon& supportShrunk() const { return support_shrunk_; }
  /// The ground plane's height: where the soles stood at reset() (every ZMP lies on it).
  double groundHeight() const { return ground_z_; }

 private:
  // The stages of step(), in order (mrac_filter.cpp), and what they share within one step.
  struct StepContext {
    TorsoMotion Md, Mm, cur;  // desired (the reference's base), modified (desired + Δ), current torso motion
    Pose Xc;  // current base pose
    Vec6 vB = Vec6::Zero();  // current base twist (body coordinates)
    Vec6 xdd_fb = Vec6::Zero();  // torso feedback on the modified motion (14-16), world
    Vec6 u = Vec6::Zero();  // Δ̈: synchronising plus modifying torso acceleration, world
    Vec6 xdd_preview = Vec6::Zero();  // the preview's acceleration [0; p̈_preview], world
    FilterMode mode = FilterMode::Tracking;
    // The maps from a base acceleration change to the net wrench change, built on first use in a step
    // (modificationMaps): the exact one G (legs following) and the paper's articulated inertia.
    bool maps = false;
    Eigen::PartialPivLU<Mat6> Glu;
    Eigen::LDLT<Mat6> IAldlt;
  };
  void referenceZmp(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& v_ref,
                    const Eigen::Ref<const VecX>& a_ref);
  FilterMode synchronise(Vec6& u);
  void upperBodyAccelerations(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& v_ref,
                              const Eigen::Ref<const VecX>& a_ref, VecX& alpha);
  void legJacobians();
  void setTorsoAcceleration(const StepContext& c, const Vec6& u, VecX& alpha);
  ZmpResult limitSynchronisation(StepContext& c, VecX& alpha);
  void modificationMaps(StepContext& c);
  Vec6 baseAccelerationFor(StepContext& c, const Vec6& dF);
  void modify(StepContext& c, VecX& alpha, ZmpResult& z);
  void limitYawMoment(StepContext& c, VecX& alpha, ZmpResult& z);
  void distribute(const ZmpResult& z);
  void torques(const VecX& alpha);
  void referenceTorques();
  bool guards(const StepContext& c);
  void legAccelerations(VecX& alpha);
  // The ZMP of acceleration alpha at the current state (data_ holds its kinematics); data_.tau keeps
  // the free-space torques of the last alpha asked, which the torques reuse (zmp_alpha_).
  ZmpResult zmpAt(const VecX& alpha);
  void supportRegion();
  Vec6 toStance(const Vec6& world) const;  // [rotation; position] parts rotated into the stance frame
  Vec6 fromStance(const Vec6& stance) const;
  double syncAccel(int j) const;  // ẍ_s of stance component j (yaw_sync_accel for the yaw with the limit)

  const Robot& robot_;
  const Model& model_;
  FilterOptions opt_;
  Data data_;
  Data data_ref_;
  VecX q_, v_;
  Vec6 delta_ = Vec6::Zero(), delta_dot_ = Vec6::Zero();
  Vec3 preview_p_ = Vec3::Zero(), preview_v_ = Vec3::Zero(), preview_a_ = Vec3::Zero();
  bool lost_ = false;
  Pose foot_target_[2];
  Vec6 foot_twist_[2] = {Vec6::Zero(), Vec6::Zero()}, foot_accel_[2] = {Vec6::Zero(), Vec6::Zero()};
  bool moving_feet_ = false;  // setFeet since reset(): the feet's targets carry rates
  FootContact feet_[2];
  Distribution reference_distribution_;
  ConvexPolygon support_, support_shrunk_;
  SupportRectangle foot_rect_[2];  // each sole's inscribed rectangle in its own frame (the yaw bound)
  Distribution yaw_split_;  // the geometric split the yaw bound takes the feet's loads from
  double ground_z_ = 0.0;
  Mat3 stance_R_ = Mat3::Identity();  // R_W,stance: yaw of the feet (x forward, z up)
  std::vector<bool> is_leg_;
  // Per-foot leg solve: J_leg q̈_leg = rhs. Legs have at most 6 joints: fixed-capacity (stack) storage.
  using MatLeg = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6>;  // 6 x n
  using MatLegT = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 6, 6>;  // n x 6
  using VecLeg = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;  // n
  Mat6X J_[2];
  MatLeg Jleg_[2];
  MatLegT L_[2];  // q̈_leg = L a_base + l  (for the exact modification map)
  VecLeg l_[2];
  Eigen::PartialPivLU<Mat6> lu_[2];  // 6-joint legs (fixed size: the solves inline)
  std::vector<Vec6> fext_;
  VecX zmp_alpha_;  // the alpha of data_.tau
  FilterStep out_;
  std::unique_ptr<GeneralDistributor> general_;
};

}  // namespace mrac
