// robot.csv: the robot-ready trajectory as plain text (docs/formats.md "robot.csv"): '#' comment lines
// (units, status, usable_until_s, verdict), a header row, then one row per control step with the time,
// the joint positions and velocities in URDF joint order, optionally the efforts and the base pose.
#pragma once

#include <ostream>
#include <string>

#include "mrac/pipeline/clip_result.hpp"
#include "mrac/pipeline/feasibility.hpp"

namespace mrac::formats {

struct RobotCsvOptions {
  bool effort = false;  // also <joint>_effort (the output torques)
  bool base = false;  // also base_x..z, base_qw..qz
};

/// Writes the CSV to `o` row by row (nothing of the size of the clip is held).
void writeRobotCsv(std::ostream& o, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                   const RobotCsvOptions& opt);
/// The same written to `path` atomically (temporary, then rename), streamed. Throws OutputError.
void writeRobotCsvFile(const std::string& path, const Model& m, const ClipResult& r, const FeasibilityReport& rep,
                       const RobotCsvOptions& opt);
/// The same CSV (the same characters) from a finished output `h5` of control rate `rate`: its time, q,
/// v (and tau with effort) read a block of 1,024 rows at a time (a streamed record does not keep v
/// and tau in memory: issue 18). Throws std::runtime_error naming the .h5 when it cannot be read.
void writeRobotCsvFromOutput(std::ostream& o, const Model& m, const std::string& h5, double rate,
                             const FeasibilityReport& rep, const RobotCsvOptions& opt);
void writeRobotCsvFileFromOutput(const std::string& path, const Model& m, const std::string& h5, double rate,
                                 const FeasibilityReport& rep, const RobotCsvOptions& opt);

}  // namespace mrac::formats
