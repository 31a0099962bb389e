// mrac inspect: describe a robot (config or directory).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <vector>

#include "commands.hpp"
#include "mrac/com.hpp"
#include "mrac/filter/support_region.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/report_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/share_dir.hpp"
#include "mrac/formats/skeleton_map.hpp"
#include "mrac/ik/cclik.hpp"
#include "mrac/ik/collision_constraint.hpp"
#include "mrac/kinematics.hpp"
#include "mrac/mocap/retarget.hpp"
#include "mrac/zmp.hpp"

namespace mrac::tool {

namespace {
struct InspectOptions {
  std::string target = formats::defaultRobot();
  std::string urdf;
  std::string skeleton_map;  // a clip's (--skeleton-map)
  std::string body_model;  // an .npz clip's SMPL-family model (--body-model)
};

int inspect_clip(const InspectOptions& o) {
  RetargetOptions ro;
  if (!o.skeleton_map.empty()) ro.skeleton_map = formats::readSkeletonMapFile(o.skeleton_map);
  formats::ClipReadOptions co;
  co.body_model = o.body_model;
  const SkeletonMotion m = formats::readClip(o.target, co);
  std::printf("clip         %s\n", o.target.c_str());
  std::printf("frames       %d at %.3f Hz (%.2f s)\n", m.num_frames, m.rate, m.num_frames / m.rate);
  std::printf("joints       %d (%d with animated translation)\n", m.jointCount(), m.num_tracks);
  std::printf("units        %s (%.6g m per unit, %s), up axis %s\n", m.units.length_unit.c_str(),
              m.units.metres_per_unit, m.units.length_origin.c_str(), m.units.up == UpAxis::Y ? "Y" : "Z");
  try {
    const Robot robot = formats::loadRobot(formats::defaultRobot());
    const RetargetModel rm = makeRetargetModel(m, robot, ro);
    std::printf("skeleton     %s naming, up axis used %s (%s)\n", rm.naming.c_str(), rm.up == UpAxis::Y ? "Y" : "Z",
                rm.up_origin.c_str());
    std::string joints;  // landmark=joint, what the naming gave
    for (int l = 0; l < kLandmarkCount; ++l) {
      const int j = rm.joint[static_cast<size_t>(l)];
      joints += std::string(l ? ", " : "") + landmarkName(static_cast<Landmark>(l)) + "=" +
                (j >= 0 ? m.joints[static_cast<size_t>(j)].name : std::string("(none)"));
    }
    std::printf("landmarks    %s\n", joints.c_str());
  } catch (const std::exception& e) {
    std::printf("skeleton     not retargetable: %s\n", e.what());
  }
  std::string names;
  for (int j = 0; j < std::min(m.jointCount(), 12); ++j) names += (j ? ", " : "") + m.joints[j].name;
  std::printf("first joints %s%s\n", names.c_str(), m.jointCount() > 12 ? ", ..." : "");
  return kOk;
}

// Text recorded in a file, safe to print: control bytes and bytes that are not UTF-8 as \xNN (a
// file passed around may hold anything in its attributes).
std::string printable(const std::string& s) {
  std::string out;
  auto hex = [&](unsigned char c) {
    char b[8];
    std::snprintf(b, sizeof b, "\\x%02X", c);
    out += b;
  };
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const int len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    bool ok = len > 0 && i + len <= s.size() && !(len == 2 && c < 0xC2) && !(len == 4 && c > 0xF4);
    for (int k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(s[i + k]) & 0xC0) == 0x80;
    if (ok && len == 3) {  // no overlong forms, no surrogates
      const unsigned char d = static_cast<unsigned char>(s[i + 1]);
      ok = !(c == 0xE0 && d < 0xA0) && !(c == 0xED && d >= 0xA0);
    }
    if (ok && len == 4) {
      const unsigned char d = static_cast<unsigned char>(s[i + 1]);
      ok = !(c == 0xF0 && d < 0x90) && !(c == 0xF4 && d >= 0x90);
    }
    if (!ok || (len == 1 && (c < 0x20 || c == 0x7F))) {
      hex(c);
      ++i;
    } else {
      out.append(s, i, static_cast<size_t>(len));
      i += static_cast<size_t>(len);
    }
  }
  return out;
}

int inspect_output(const InspectOptions& o) {
  const formats::ClipFile f = formats::readClipOutput(o.target);
  auto attr = [&](const char* k) {
    auto it = f.attributes.find(k);
    return it == f.attributes.end() ? std::string("?") : printable(it->second);
  };
  std::printf("output       %s (mrac %s)\n", o.target.c_str(), attr("mrac_version").c_str());
  std::printf("clip         %s (sha256 %s)\n", attr("clip").c_str(), attr("clip_sha256").substr(0, 16).c_str());
  std::printf("robot        %s (%s)\n", attr("robot").c_str(), attr("robot_config").c_str());
  std::printf("steps        %d at %s Hz, nq %d, nv %d\n", f.result.steps(), attr("rate").c_str(), f.result.q.cols,
              f.result.v.cols);
  std::printf("parameters   %s\n", attr("parameters").c_str());
  const auto report = f.attributes.find("report");
  if (report == f.attributes.end() || report->second.empty()) {
    std::printf("verdict      (no report recorded)\n");
    return kOk;
  }
  formats::ReportDigest rep;
  try {
    rep = formats::reportDigest(o.target, report->second);
  } catch (const std::runtime_error&) {
    std::printf("verdict      (the recorded report, attribute 'report', is not a JSON object)\n");
    return kOk;
  }
  std::printf("verdict      %s\n", !rep.verdict.empty()
                                       ? printable(rep.verdict).c_str()
                                       : "? (the recorded report, attribute 'report', has no verdict)");
  for (const std::string& why : rep.reasons) std::printf("             - %s\n", printable(why).c_str());
  return kOk;
}

int run_inspect(const InspectOptions& o) {
  try {
    if (formats::isClipFile(o.target)) return inspect_clip(o);
    if (o.target.size() > 3 && o.target.compare(o.target.size() - 3, 3, ".h5") == 0) return inspect_output(o);
    // Any other file must be a robot config (.json): a .fbx read as JSON gave a JSON parse error.
    std::string ext = std::filesystem::path(o.target).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (std::filesystem::is_regular_file(o.target) && ext != ".json") {
      std::cerr << "mrac inspect: " << o.target << ": "
                << (ext.empty() ? std::string("a file without an extension is not a format mrac reads")
                                : "'" + ext + "' is not a format mrac reads")
                << "; mrac inspect takes a robot (a name, a folder or its .json config), a mocap clip (.bvh, .amc "
                   "with its .asf, .c3d markers, or an AMASS .npz with --body-model) "
                   "or an mrac output (.h5)\n";
      return kBadInput;
    }
    const Robot robot = formats::loadRobot(o.target, o.urdf);
    const Model& m = robot.model;
    Data d(m);
    const VecX& q = robot.standing_q;
    const Vec3 com = centerOfMass(m, d, q);
    const VecX zero = VecX::Zero(m.nv);
    const ZmpResult z = computedZmp(m, d, q, zero, zero);
    updateFramePlacements(m, d);
    std::printf("robot        %s (%s)\n", m.name.c_str(), formats::robotConfigPath(o.target).c_str());
    std::printf("urdf         %s\n", m.source.c_str());
    std::printf("base link    %s\n", m.body_name[0].c_str());
    std::printf("mass         %.3f kg\n", m.total_mass);
    std::printf("DoF          %d actuated + 6 floating base (nq %d, nv %d), %d bodies, %zu frames\n", m.nj, m.nq, m.nv,
                m.nb, m.frames.size());
    std::printf("standing     CoM (%.4f, %.4f, %.4f) m\n", com.x(), com.y(), com.z());
    if (z.supported)
      std::printf("standing ZMP (%.4f, %.4f, 0) m, normal force %.2f N\n", z.p.x(), z.p.y(), z.f_net(5));
    else
      std::printf("standing ZMP undefined (normal force %.3f N)\n", z.f_net(5));
    for (int s = 0; s < 2; ++s) {
      const Pose sole = d.oMf[robot.feet[s].sole_frame];
      const ResolvedFoot& f = robot.feet[s];
      auto jointName = [&](int k) { return m.joint_name[m.bodyOfJoint(f.leg_joints[static_cast<size_t>(k)])].c_str(); };
      std::printf("%-12s sole at (%.4f, %.4f, %.4f), %zu leg joints, hip %s, knee %s\n",
                  s == kRight ? "right foot" : "left foot", sole.p.x(), sole.p.y(), sole.p.z(), f.leg_joints.size(),
                  jointName(f.hip), jointName(f.knee));
    }
    // The standing support: the hull of both soles, and how far inside it the standing ZMP is.
    {
      std::vector<Vec2> pts;
      for (int s = 0; s < 2; ++s)
        for (const Eigen::Vector2d& v : robot.config.feet[s].sole_polygon)
          pts.push_back(d.oMf[robot.feet[s].sole_frame].act(Vec3(v.x(), v.y(), 0)).head<2>());
      const ConvexPolygon hull = ConvexPolygon::hull(pts.data(), static_cast<int>(pts.size()));
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
      for (int i = 0; i < hull.size(); ++i) {
        x0 = std::min(x0, hull.vertex(i).x()), x1 = std::max(x1, hull.vertex(i).x());
        y0 = std::min(y0, hull.vertex(i).y()), y1 = std::max(y1, hull.vertex(i).y());
      }
      std::printf("support      %d vertices, x %.3f to %.3f, y %.3f to %.3f m, %.1f cm², narrowest %.1f cm",
                  hull.size(), x0, x1, y0, y1, 1e4 * hull.area(), 100 * hull.minimumWidth());
      if (z.supported) std::printf("; standing ZMP %.1f cm inside its edge", -100 * hull.signedDistance(z.p.head<2>()));
      std::printf("\n");
    }
    // Task frames in the standing posture (what the retargeting scales to and the IK tracks).
    for (const auto& [landmark, frame] : robot.task_frames) {
      const Vec3 p = d.oMf[frame].p;
      std::printf("%-12s %-10s %-24s (%.4f, %.4f, %.4f) m\n",
                  landmark == robot.task_frames.front().first ? "task frames" : "", landmark.c_str(),
                  m.frames[frame].name.c_str(), p.x(), p.y(), p.z());
    }
    std::printf("capsules     %zu (%zu pairs checked)\n", robot.capsules.size(), robot.capsule_pairs.size());
    // The closest capsule pairs standing: a pair under the IK's collision margin is pushed apart (or
    // frozen) from the first step, whatever the clip (docs/robot-config.md).
    {
      std::vector<std::pair<double, int>> pairs;
      for (int k = 0; k < static_cast<int>(robot.capsule_pairs.size()); ++k)
        pairs.push_back({ik::capsulePairClearance(robot, d, k).clearance, k});
      std::sort(pairs.begin(), pairs.end());
      const double margin = ik::IkOptions().collision_margin;
      for (size_t i = 0; i < pairs.size() && (i < 3 || pairs[i].first < margin); ++i) {
        const auto& [a, b] = robot.capsule_pairs[static_cast<size_t>(pairs[i].second)];
        std::printf(
            "%-12s %6.2f cm  %s – %s%s\n", i == 0 ? "closest" : "", 100 * pairs[i].first,
            robot.capsules[static_cast<size_t>(a)].frame >= 0
                ? m.frames[robot.capsules[static_cast<size_t>(a)].frame].name.c_str()
                : "?",
            robot.capsules[static_cast<size_t>(b)].frame >= 0
                ? m.frames[robot.capsules[static_cast<size_t>(b)].frame].name.c_str()
                : "?",
            pairs[i].first < margin
                ? "  (under the IK's collision margin: held apart from the first step; move the capsules or add "
                  "the pair to collision_ignore)"
                : "");
      }
    }
    // Per joint: the standing posture and the URDF limits ("-" where the URDF gives none).
    std::printf("joints       %-26s %9s %9s %9s %9s %9s\n", "name", "standing", "lower", "upper", "velocity", "effort");
    int unlimited = 0;
    for (int j = 0; j < m.nj; ++j) {
      auto num = [](double x, bool given) {
        char b[32];
        std::snprintf(b, sizeof b, "%.3f", x);
        return given ? std::string(b) : std::string("-");
      };
      std::printf("             %-26s %9.3f %9s %9s %9s %9s\n", m.joint_name[m.bodyOfJoint(j)].c_str(),
                  robot.standing_q(m.jointQ(j)), num(m.lower[j], m.bounded[j]).c_str(),
                  num(m.upper[j], m.bounded[j]).c_str(),
                  std::isfinite(m.velocity_limit[j]) ? num(m.velocity_limit[j], true).c_str() : "-*",
                  num(m.effort_limit[j], std::isfinite(m.effort_limit[j])).c_str());
      unlimited += std::isfinite(m.velocity_limit[j]) ? 0 : 1;
    }
    std::printf("             (positions in rad or m, velocities in rad/s or m/s, efforts in N m or N)\n");
    if (unlimited > 0)
      std::printf(
          "             * %d joints without a URDF velocity limit: the IK keeps them under %.0f rad/s "
          "(docs/ik.md)\n",
          unlimited, kFallbackVelocityLimit);
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "mrac inspect: " << e.what() << "\n";
    return kBadInput;
  }
}
}  // namespace

void setup_inspect(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<InspectOptions>();
  CLI::App* sub = app.add_subcommand("inspect", "Describe a robot, a mocap clip or an mrac output file");
  sub->add_option(
      "target", opt->target,
      "Robot by name, directory or config JSON (default: the bundled robot), a .bvh/.amc/.c3d/.npz clip, or an "
      "output .h5");
  sub->add_option("--urdf", opt->urdf, "Use this URDF instead of the one the config names");
  sub->add_option("--skeleton-map", opt->skeleton_map,
                  "A clip's skeleton map: landmark -> joint name(s), JSON (docs/mocap.md)");
  sub->add_option("--body-model", opt->body_model,
                  "The SMPL, SMPL-H or SMPL-X body model .npz of an AMASS / SMPL-family .npz clip (docs/mocap.md)");
  sub->footer(
      "A clip: its frames, units, the naming table its skeleton matches and each landmark's joint.\n\n"
      "Examples:\n  mrac inspect\n  mrac inspect h1\n  mrac inspect data/demo_reach_wave.bvh\n  mrac inspect "
      "clip.bvh --skeleton-map map.json\n  mrac inspect mrac-out/demo_reach_wave.h5");
  sub->callback([opt, &exit_code]() { exit_code = run_inspect(*opt); });
}

}  // namespace mrac::tool
