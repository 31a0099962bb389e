// HDF5 output of one clip (docs/formats.md): self-describing, chunked and compressed, written to a
// temporary name and renamed, so a crash never leaves a half-written file.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "mrac/pipeline/clip_result.hpp"
#include "mrac/verify/closed_loop.hpp"
#include "mrac/verify/replay.hpp"

namespace mrac::formats {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OutputMetadata {
  std::string mrac_version = MRAC_VERSION;
  std::string robot_name, robot_config, urdf_path, urdf_sha256, config_sha256;
  std::string clip_path, clip_sha256;
  std::string parameters_json;  // the exact parameters of the run
  std::string report_json;  // the feasibility report (also written as its own file)
  // links/: every link's world pose at every step (docs/formats.md): 7 doubles per link and step, +74 %
  // on the demo clip's file (8.1 of 18.9 MB on ASIMO's 41 links): written only when asked
  // (--link-poses; the exports compute the bodies' poses from q themselves).
  bool link_poses = false;
};

/// A streamed record (result.sink, from hdf5RecordSinks(path, ...)) is finished in its temporary instead.
/// `verification` (mrac verify), when given, is written under verify/ (filtered, reference), and
/// `closed_loop` (mrac verify --mode closed-loop) under verify/closed_loop.
void writeHdf5(const std::string& path, const Robot& robot, const ClipResult& result, const OutputMetadata& meta,
               const verify::Verification* verification = nullptr,
               const verify::ClosedLoopResult* closed_loop = nullptr);

/// What a streamed record keeps in memory besides the report page's tables (time, q, the ZMPs, torso
/// poses and delta, preview, feet forces and ZMPs, mode, support, reference q): v, a and tau for the
/// exports (robot.csv and the trajectory JSON read the finished .h5 back).
struct StreamKeep {
  bool q = false, v = false, a = false, tau = false;
};

/// PipelineOptions::record_sink for the output `path` (issue 18, docs/formats.md "Streamed writing"):
/// each filter run's record goes to its own temporary of `path` (NAME.h5.tmp-PID for the first run,
/// NAME.h5.tmp-PID.N for the N-th rerun), as extendible datasets chunked by kRecordChunk rows, appended a
/// chunk at a time; a discarded run's temporary is removed with its record. writeHdf5 of the kept
/// record writes the rest (attributes, names, verify/) into it and renames it to `path`. `robot` must
/// outlive the records.
std::function<std::shared_ptr<RecordSink>()> hdf5RecordSinks(const std::string& path, const Robot& robot,
                                                             bool link_poses, StreamKeep keep);

/// Writes `text` to `path` atomically (temporary file in the same folder, then rename).
void writeFileAtomic(const std::string& path, const std::string& text);

/// Column names of q and v (e.g. "base_x", "base_qw", "r_knee"; "base_wx", "base_vx", ...).
std::vector<std::string> positionColumns(const Model& m);
std::vector<std::string> velocityColumns(const Model& m);

}  // namespace mrac::formats
