#include "clip_file.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_reader.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/sha256.hpp"
#include "mrac/formats/share_dir.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReopenedClip::attr(const char* k) const {
  auto it = file.attributes.find(k);
  return it == file.attributes.end() ? std::string() : it->second;
}

namespace {

// The recorded robot, found again: its config and URDF as recorded (absolute paths since issue 13;
// files written before recorded them as typed, relative to the folder mrac ran in). Where the
// recorded config is gone or was relative, the bundled robot of the same name is used when its
// config has the recorded SHA-256; else the message says to pass --robot.
void findRecordedRobot(ReopenedClip& c) {
  const bool there = fs::is_regular_file(c.robot_arg) || fs::is_directory(c.robot_arg);  // a config or its folder
  if (there && (c.urdf.empty() || fs::is_regular_file(c.urdf))) return;
  const std::string name = c.attr("robot"), sha = c.attr("robot_config_sha256");
  const fs::path bundled = fs::path(formats::bundledModelsDir()) / name / (name + ".json");
  if (!name.empty() && fs::is_regular_file(bundled) && !sha.empty() && formats::sha256File(bundled.string()) == sha) {
    c.robot_arg = bundled.string();
    c.urdf.clear();  // the bundled config's own URDF
    return;
  }
  throw std::runtime_error(c.path + ": its robot " + (name.empty() ? std::string("(unnamed)") : name) +
                           " was recorded at " + c.robot_arg + (c.urdf.empty() ? "" : " (URDF " + c.urdf + ")") +
                           ", which is not there from this folder, and no bundled robot has its config: pass --robot");
}

}  // namespace

json recordedParameters(const std::string& path, const formats::ClipFile& file) {
  const auto it = file.attributes.find("parameters");
  return formats::recordedParameters(path, it == file.attributes.end() ? std::string() : it->second);
}

void rebuildReport(ReopenedClip& c, double friction) {
  const std::string& path = c.path;
  c.params = recordedParameters(path, c.file);
  if (c.robot.model.nq != c.file.result.q.cols)
    throw std::runtime_error(path + ": recorded for a robot with nq = " + std::to_string(c.file.result.q.cols) + ", " +
                             c.robot_arg + " has nq = " + std::to_string(c.robot.model.nq));
  FeasibilityOptions fo;
  fo.friction_coefficient = friction > 0 ? friction : c.params.value("friction", fo.friction_coefficient);
  c.report = ClipReport();
  c.report.feasibility = assessFeasibility(c.robot, c.file.result, c.params.value("margin", kDefaultSupportMargin), fo);
  c.report.clip = c.attr("clip");
  c.report.robot = c.robot.model.name;
  formats::mergeRecordedReport(path, c.attr("report"), c.report);
  FeasibilityReport& rep = c.report.feasibility;
  addClearanceReason(rep);  // as processMotion: the recorded clearance below the recorded margin, the pair named
  c.file.result.clip_end = clipEnd(rep);  // not in the tables: from the recorded report, for the page's marks
}

ReopenedClip reopenClip(const std::string& path, const std::string& robot, double friction) {
  ReopenedClip c;
  c.path = path;
  c.file = formats::readClipOutput(path);
  c.robot_arg = robot.empty() ? c.attr("robot_config") : robot;
  c.urdf = robot.empty() ? c.attr("urdf") : "";
  if (robot.empty()) findRecordedRobot(c);
  c.robot = formats::loadRobot(c.robot_arg, c.urdf);
  rebuildReport(c, friction);
  return c;
}

void rewriteOutputs(const ReopenedClip& c, bool rewrite_h5, const std::vector<double>& snapshot_times) {
  const fs::path base = fs::path(c.path).replace_extension("");
  const verify::Verification* v = c.file.verification ? &*c.file.verification : nullptr;
  const verify::ClosedLoopResult* cl = c.file.closed_loop ? &*c.file.closed_loop : nullptr;
  const std::string report_text = formats::reportJson(c.report);
  if (rewrite_h5) {
    formats::OutputMetadata meta;
    meta.robot_name = c.attr("robot");
    meta.robot_config = c.attr("robot_config");
    meta.config_sha256 = c.attr("robot_config_sha256");
    meta.urdf_path = c.attr("urdf");
    meta.urdf_sha256 = c.attr("urdf_sha256");
    meta.clip_path = c.attr("clip");
    meta.clip_sha256 = c.attr("clip_sha256");
    meta.parameters_json = c.attr("parameters");
    meta.report_json = report_text;
    meta.link_poses = c.file.has_link_poses;  // kept as written
    formats::writeHdf5(c.path, c.robot, c.file.result, meta, v, cl);
  }
  formats::writeFileAtomic(base.string() + ".report.json", report_text);
  formats::writeHtmlReport(base.string() + ".html", c.robot, c.file.result, c.report.feasibility,
                           fs::path(c.attr("clip")).filename().string(), v, cl, snapshot_times);
}

}  // namespace mrac::tool
