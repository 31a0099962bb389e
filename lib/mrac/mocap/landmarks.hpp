// Landmark motion: the hand-off between retargeting (mocap → robot-scaled semantic landmarks) and
// the constrained closed-loop IK (landmarks → robot joint motion).
//
// World frame of the robot: z up, ground z = 0, the subject facing +x at the first frame, feet
// centred on the origin; lengths already scaled from the human to the robot (metres).
#pragma once

#include <algorithm>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "mrac/mocap/contact_phases.hpp"
#include "mrac/spatial.hpp"

namespace mrac {

/// Semantic human landmarks (method.md §6). Order is fixed; names are the robot config's task_frames keys.
enum class Landmark : int {
  Pelvis = 0,
  Chest,
  Head,
  RShoulder,
  RElbow,
  RHand,
  LShoulder,
  LElbow,
  LHand,
  RHip,
  RKnee,
  RAnkle,
  LHip,
  LKnee,
  LAnkle,
  Count
};
constexpr int kLandmarkCount = static_cast<int>(Landmark::Count);

/// "pelvis", "chest", "head", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", ... "l_ankle".
const char* landmarkName(Landmark l);

struct LandmarkFrame {
  std::array<Vec3, kLandmarkCount> p;  // positions, world, robot scale
  std::array<Mat3, kLandmarkCount> R;  // orientations (meaningful for pelvis, chest, head, hands)
  std::array<bool, kLandmarkCount> valid{};  // false: the skeleton has no such landmark
};

/// How the actor's motion becomes robot tasks (docs/mocap.md "Task modes", method.md §8).
///  whole-body: the pelvis landmark follows the actor's pelvis in the world (within the torso limits);
///  upper-body: the paper's setting: every landmark relative to the actor's trunk heading (the pelvis'
///              horizontal position and yaw), so the robot's torso keeps its standing place and heading
///              (the IK moves it horizontally to keep the CoM over the feet), height and tilt follow the
///              actor, the arms, chest and head follow the actor relative to the trunk;
///  auto:       upper-body when the actor's feet move (TaskModeOptions), else whole-body;
///  stepping:   whole-body landmarks whose feet step (issue 12, docs/stepping.md): the footsteps planned
///              from the actor's contact phases, the IK per phase, the filter on the changing support.
enum class TaskMode { WholeBody = 0, UpperBody = 1, Auto = 2, Stepping = 3 };
const char* taskModeName(TaskMode m);  // "whole-body", "upper-body", "auto", "stepping"
/// Parses "whole-body" | "upper-body" | "auto" | "stepping"; false for anything else.
bool parseTaskMode(const std::string& text, TaskMode& out);

/// A clip's landmark frames made as they are asked for (issue 18: the landmarks of a long clip not held
/// whole; retarget.hpp's retarget(..., on_demand)): a window of the frames around the last ones asked
/// for is kept, any other is made again.
class LandmarkFrameSource {
 public:
  virtual ~LandmarkFrameSource() = default;
  virtual int size() const = 0;
  /// Frame i (0 ≤ i < size()). The reference stays valid while the frames asked for after it are
  /// within kLandmarkWindow frames of it.
  virtual const LandmarkFrame& frame(int i) const = 0;
  /// The same frames low-passed (lowPassFrame over the whole source, `w` its weights), a new source.
  virtual std::shared_ptr<const LandmarkFrameSource> lowPassed(const std::vector<double>& w) const = 0;
  /// Its first n frames (n ≤ size(); a low-pass then reaches only those), a new source.
  virtual std::shared_ptr<const LandmarkFrameSource> prefix(int n) const = 0;
};
constexpr int kLandmarkWindow = 64;

struct LandmarkMotion {
  double rate = 0.0;  // frames per second
  std::vector<LandmarkFrame> frames;  // the frames, or (empty) made by `frame_source`
  std::shared_ptr<const LandmarkFrameSource> frame_source;  // null: the frames are `frames`
  std::string source;  // clip file
  TaskMode tasks = TaskMode::WholeBody;  // the mode the landmarks were made in (never Auto)
  TaskMode tasks_requested = TaskMode::WholeBody;
  std::string tasks_reason;  // one sentence: why this mode (what the actor's feet do)
  double actor_foot_travel = 0.0;  // m, robot scale: largest horizontal ankle displacement
  double actor_foot_travel_at = 0.0;  // s from the first frame kept: when it happened
  double actor_turn = 0.0;  // rad: largest change of the actor's pelvis heading
  double leg_scale = 1.0;  // robot leg length / actor leg length (retargeting's s)
  std::array<double, 2> robot_leg_length{};  // thigh + shank of the robot standing, [right, left] [m]
  // The actor's foot headings per frame [right, left]: the horizontal direction heel → toe in the
  // normalised human world (the robot's in whole-body mode), unwrapped [rad] (footsteps.hpp).
  std::array<std::vector<double>, 2> actor_foot_yaw;
  ContactSchedule actor_contacts;  // when the actor's feet stand and swing (contact_phases.hpp), per frame

  int frameCount() const { return frame_source ? frame_source->size() : static_cast<int>(frames.size()); }
  /// Frame i, from `frames` or made by `frame_source` (LandmarkFrameSource::frame: how long it stays).
  const LandmarkFrame& frame(int i) const {
    return frame_source ? frame_source->frame(i) : frames[static_cast<size_t>(i)];
  }
  /// Keeps the first n frames.
  void keepFirst(int n);
  /// The frames and the source released (the rest stays).
  void releaseFrames();
};

/// The Gaussian low-pass of landmark frames (ik/landmark_resampling.hpp, smoothLandmarks): its weights
/// for σ of `sigma_frames` frames, w[d + half] for d = −half … half (half = ⌈3σ⌉); empty when σ ≤ 0.1
/// frame (no low-pass).
std::vector<double> lowPassWeights(double sigma_frames);
/// Frame i of n low-passed with weights w from its input frames input(j) (j = i − half … i + half
/// within the clip), into `out` (out.valid and the invalid landmarks: frame i's).
template <typename Input>
void lowPassFrame(Input&& input, int n, int i, const std::vector<double>& w, LandmarkFrame& out) {
  const int half = static_cast<int>(w.size() / 2);
  const LandmarkFrame& a = input(i);
  if (&out != &a) out = a;
  for (int l = 0; l < kLandmarkCount; ++l) {
    if (!a.valid[l]) continue;
    Vec3 p = Vec3::Zero(), r = Vec3::Zero();
    double W = 0;
    for (int j = std::max(0, i - half); j <= std::min(n - 1, i + half); ++j) {
      const LandmarkFrame& b = input(j);
      if (!b.valid[l]) continue;
      const double wj = w[static_cast<size_t>(j - i + half)];
      p += wj * b.p[l];
      r += wj * log3(a.R[l].transpose() * b.R[l]);
      W += wj;
    }
    out.p[l] = p / W;
    out.R[l] = a.R[l] * exp3(r / W);
  }
}

/// The landmarks' positions kept for a picture of the actor (the report's viewer, formats/robot_viewer):
/// every `stride`-th frame of a LandmarkMotion, frame k at output time start + k / rate. Bounded: at most
/// `max_frames` frames and `max_rate` frames a second, whatever the clip's length (decimateLandmarks).
struct LandmarkTrack {
  double start = 0;  // s: output time of the first kept frame (the clip's frame 0: the IK's lead-in)
  double rate = 0;  // kept frames per second (0: no track)
  std::array<bool, kLandmarkCount> valid{};  // of the first frame
  std::vector<std::array<Vec3, kLandmarkCount>> p;  // positions, world, robot scale

  bool empty() const { return p.empty(); }
};
LandmarkTrack decimateLandmarks(const LandmarkMotion& m, double start, int max_frames = 1500, double max_rate = 30.0);

}  // namespace mrac
