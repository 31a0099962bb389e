// The settings shared by `run` and `batch`: flags, the JSON parameter file, the pipeline options they
// make, and the outputs of one clip.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/share_dir.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/pipeline/process.hpp"
#include "mrac/robot.hpp"
#include "verify_clip.hpp"

namespace mrac::tool {

struct RunSettings {
  std::string robot = formats::defaultRobot();
  std::string urdf;
  double rate = 200.0;  // control rate [Hz]
  double speed = 1.0;  // clip replay speed
  std::string tasks = "auto";  // whole-body | upper-body | auto (RetargetOptions::tasks)
  double margin = -1;  // support safety margin [m]; < 0 until given or resolved: the robot's (resolveRobotDefaults)
  std::string modification = "exact";  // exact | paper
  std::string distribution = "auto";  // auto | geometric | optimised
  std::string preview = "auto";  // off | auto | on (PipelineOptions::preview)
  std::string yaw_limit = "on";  // on | off (FilterOptions::friction: the yaw moment kept within friction)
  std::string timing = "clip";  // clip | froude (PipelineOptions::froude_timing)
  int skip_frames = 0;
  double units = 0.0;  // metres per file unit (0: from the file)
  std::string asf;
  double amc_rate = 120.0;
  std::string skeleton_map;  // --skeleton-map FILE (loadSkeletonMap reads it)
  SkeletonMap skeleton_map_loaded;  // its landmarks (RetargetOptions::skeleton_map)
  std::string skeleton_map_sha256;  // its bytes' hash, recorded in the parameters
  std::string body_model;  // --body-model FILE: the SMPL-family model of .npz motions (loadBodyModel reads it)
  std::shared_ptr<const formats::SmplModel> body_model_loaded;
  std::string body_model_sha256;  // its bytes' hash, recorded in the parameters
  double friction = 0.7;
  double collision_margin = 0.02;
  double landmark_smoothing = 0.04;  // s: σ of the IK's landmark pre-filter (0 = none)
  bool no_collision = false;
  std::string params_file;
  std::string json_trajectory = "no";  // no | yes | auto (clips under 60 s)
  bool csv_effort = false;  // robot.csv: also the joint torques
  bool csv_base = false;  // robot.csv: also the base pose
  bool verify = false;  // replay the output (and the reference) in MuJoCo
  std::vector<std::string> exports;  // --export npz | mujoco | ros2 (repeatable): written beside the .h5
  double output_fps = 0;  // --output-fps: the exports' rate (0: the control rate)
  bool clip_only = false;  // --clip-only: the exports without the lead-in and the return to standing
  bool link_poses = false;  // --link-poses: every link's world pose per step in the .h5 (links/)
  std::string progress =
      "auto";  // run only: auto (when stderr is a terminal) | yes | no; not a parameter of the output
  VerifySettings sim;
};

/// A parameter file that cannot be used: the message starts with the file and names the key (or the
/// line and column of malformed JSON).
class ParamsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The readers' frame limit (BvhReadOptions / AsfAmcReadOptions::max_frames): the bound of --skip-frames.
constexpr int kMaxClipFrames = 10'000'000;
/// The ceiling of the control steps of one clip, (duration / speed + lead-in + lead-out) × rate: about
/// 3.7 kB of memory each today (docs/performance.md: peak RSS measured), so about 3.7 GB at the ceiling (83 min at 200
/// Hz).
constexpr long kMaxControlSteps = 1'000'000;
/// The ceiling of the landmark pre-filter's work: mocap frames × its window (2·⌈3σ × frame rate × speed⌉ + 1
/// frames), each for every landmark.
constexpr double kMaxSmoothingWork = 2e9;

/// Registers the flags on a subcommand.
void addRunFlags(CLI::App* sub, RunSettings& s);
/// Applies a JSON parameter file: its keys are the flag names (without dashes, '-' as '_'); flags given
/// on the command line win. Throws ParamsError naming the file and the key (a value out of its flag's
/// range included: the flags' validators run on the file's values too).
void applyParamsFile(CLI::App* sub, RunSettings& s);
/// Reads --skeleton-map (when given) into skeleton_map_loaded and skeleton_map_sha256. Throws MocapError
/// naming the file (and the line) of a map that cannot be read or used (formats/skeleton_map.hpp).
void loadSkeletonMap(RunSettings& s);
/// Settings whose default is the robot's, once it is loaded: the support margin, when --margin (or the
/// params file) gave none, robotSupportMargin (its config's support_margin_fraction of the sole's
/// length, else 1.5 cm). Before settingsJson and pipelineOptions, so the outputs record the value used.
void resolveRobotDefaults(RunSettings& s, const Robot& robot);
/// Reads --body-model (when given) into body_model_loaded and body_model_sha256, once for every clip.
/// Throws MocapError naming the file and the missing key or bad shape (formats/smpl_reader.hpp).
void loadBodyModel(RunSettings& s);
/// The control steps a clip makes with these settings: (its duration / speed + lead-in + lead-out) × rate.
long controlSteps(const SkeletonMotion& motion, const RunSettings& s);
/// Refuses a clip whose control steps (or the landmark pre-filter's work, or, with --verify, the
/// simulation steps) pass their ceiling, naming the clip, its duration and the flags that make the
/// count. Throws std::invalid_argument (a usage error).
void checkClipWorkload(const SkeletonMotion& motion, const RunSettings& s);
/// The disk a clip's run takes in its output folder, bytes, estimated from its control steps and the
/// robot: the .h5 (q, v, a, τ and the reference's, the other 140 doubles a step, the links' poses with
/// --link-poses), robot.csv (about 13 characters a value), the page (a few MB at most) and, while the
/// clip runs, the IK's trajectory (nq + 2 nv doubles a step) and the clip's frames spilled.
double clipDiskNeed(const SkeletonMotion& motion, const Robot& robot, const RunSettings& s);
/// Throws formats::OutputError when `folder`'s file system has less than `need` bytes free for this
/// user (statvfs), naming the folder, what is free and what `what` needs: refused before the work, not
/// an hour into it. Nothing when the free space cannot be read, or with MRAC_SKIP_DISK_CHECK=1 in the
/// environment (a compressing file system, where the outputs take less than they hold).
void checkFreeSpace(const std::string& folder, double need, const std::string& what);
/// The clips `batch` processes at once: `requested`, capped at the machine's cores (with a warning in
/// `warning`) unless `over_cores`, and never more than the clips.
int batchJobs(int requested, bool over_cores, size_t clips, std::string* warning);
/// The parser behind applyParamsFile: `text` is the file's content, `source` names it in messages.
/// `sub` must carry the run flags (addRunFlags). Throws ParamsError; what the fuzz harness calls.
void applyParamsText(CLI::App* sub, RunSettings& s, const std::string& text, const std::string& source);
/// The effective parameters as JSON text (recorded in every output) and its SHA-256.
std::string settingsJson(const RunSettings& s);

PipelineOptions pipelineOptions(const RunSettings& s);
/// How to read clips with these settings.
formats::ClipReadOptions clipReadOptions(const RunSettings& s);
/// `dir` when it is a folder, else the nearest folder above it (".": none named).
std::string existingFolderOf(const std::string& dir);

struct ClipPaths {
  std::string h5, report, html, csv, json;
  std::vector<std::pair<std::string, std::string>> exports;  // format, file (formats::exportPathBeside)
  std::vector<std::string> exportFiles() const;  // every file the exports write (the MJCF, base path beside)
};
/// `exports`: the --export formats, their files beside the .h5.
ClipPaths clipPaths(const std::string& out_dir, const std::string& name, const std::vector<std::string>& exports = {});

/// Streams the record of `motion` to the temporary of `h5` (PipelineOptions::record_sink, issue 18)
/// unless the settings need the whole record in memory: --verify (the replays read every table).
/// What the other outputs read is kept (formats::StreamKeep: v, a and tau for the exports); robot.csv
/// and the trajectory JSON, when written, read the finished .h5 back. The IK's trajectory is spilled
/// to an unnamed file in the output's folder (PipelineOptions::trajectory_spill).
void streamRecord(PipelineOptions& o, const std::string& h5, const Robot& robot, const RunSettings& s);

struct ClipInputs {
  std::string clip_path, clip_sha256, params_json, params_sha256;
};

/// Writes the HDF5, the exports (--export, resampled to --output-fps, --clip-only: formats::writeExport),
/// the HTML report, robot CSV and (small clips) trajectory JSON, and last the report JSON, each atomically.
/// `verification`, when given, goes into the HDF5 (verify/), the report JSON ("verify") and the page.
void writeClipOutputs(const ClipPaths& paths, const Robot& robot, const ClipOutput& out, const ClipInputs& in,
                      const RunSettings& s, const verify::Verification* verification = nullptr);

/// The input record written in a report matches `in` and every output (the exports included) exists (used
/// by batch to skip finished clips).
bool outputsMatch(const ClipPaths& paths, const ClipInputs& in);

}  // namespace mrac::tool
