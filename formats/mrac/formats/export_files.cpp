// One export written by name (export.hpp writeExport): what `mrac export`, and `run` / `batch` with
// --export, call; the files each format writes beside an output (exportFiles).
#include <filesystem>
#include <stdexcept>

#include "mrac/formats/export.hpp"
#include "mrac/formats/regular_file.hpp"

namespace mrac::formats {

namespace fs = std::filesystem;

const std::vector<std::string>& exportFormats() {
  static const std::vector<std::string> f = {"npz", "mujoco", "ros2"};
  return f;
}

std::string exportPathBeside(const std::string& h5, const std::string& format) {
  const std::string base = fs::path(h5).replace_extension("").string();
  if (format == "npz") return base + ".npz";
  if (format == "mujoco") return base + ".mujoco.npz";
  if (format == "ros2") return base + ".ros2.yaml";
  throw std::invalid_argument("unknown export format '" + format + "' (expected npz, mujoco or ros2)");
}

std::vector<std::string> exportFiles(const std::string& out, const std::string& format, bool given_mjcf) {
  if (format == "mujoco" && !given_mjcf) return {out, fs::path(out).replace_extension(".xml").string()};
  if (format == "ros2") return {out, fs::path(out).replace_extension(".base_path.yaml").string()};
  return {out};
}

std::string writeExport(const std::string& format, const std::string& out, const Robot& robot,
                        const std::string& robot_arg, const std::string& urdf, const ExportMotion& m,
                        const std::string& given_mjcf) {
  if (!given_mjcf.empty() && format != "mujoco")
    throw std::invalid_argument("a given MJCF goes with the mujoco export, not " + format);
  const std::vector<std::string> files = exportFiles(out, format, !given_mjcf.empty());
  if (format == "npz") {
    writeGmrNpz(out, robot, m);
    return "";
  }
  if (format == "mujoco" && !given_mjcf.empty()) {
    std::string mjcf, why;
    if (!readRegularFile(given_mjcf, 64u << 20, mjcf, why))  // Menagerie's MJCFs: 10-30 kB
      throw std::runtime_error(given_mjcf + ": " + why);
    writeMujocoExport(out, given_mjcf, mjcf, robot.model, m, false);
    return ", in the joint order of " + given_mjcf;
  }
  if (format == "mujoco") {
    writeMujocoExport(out, files[1], exportMjcf(readRobotFiles(robot_arg, urdf)), robot.model, m);
    return ", MJCF " + files[1];
  }
  if (format == "ros2") {
    writeRos2Trajectory(out, files[1], robot.model.name, m);
    return ", base " + files[1];
  }
  throw std::invalid_argument("unknown export format '" + format + "' (expected npz, mujoco or ros2)");
}

}  // namespace mrac::formats
