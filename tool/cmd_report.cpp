// mrac report: regenerate the feasibility report (JSON and HTML) of an output file.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "clip_file.hpp"
#include "commands.hpp"
#include "flag_bounds.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/robot_snapshots.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
struct ReportOptions {
  std::vector<std::string> files;
  std::string robot;  // overrides the recorded robot config
  double friction = 0;
  std::string figures;  // folder for the plots as SVG files
  std::string overlay;  // SVG path prefix: the reference and filtered ZMP of every file in one plot
  std::vector<double> snapshot_times;  // --snapshots: the robot snapshots' times (empty: defaults)
};

// The paper's fig. 5: one clip at several speeds, the reference ZMP x and y of each file over the
// clip's own time ((t - lead-in) x speed), with the filtered ZMP of the fastest.
void writeOverlay(const ReportOptions& o) {
  std::vector<formats::OverlaySeries> sx, sy;
  // One series per axis over the clip's own time.
  auto add = [&](const ClipResult& r, const Table& zmp, double speed, const char* what, bool dashed) {
    char label[64];
    std::snprintf(label, sizeof label, "%s x%.3g", what, speed);
    formats::OverlaySeries x{label, {}, {}, dashed}, y{label, {}, {}, dashed};
    for (int k = 0; k < r.steps(); ++k) {
      x.x.push_back((r.time(k, 0) - r.lead_in) * speed);
      x.y.push_back(zmp(k, 0));
      y.y.push_back(zmp(k, 1));
    }
    y.x = x.x;
    sx.push_back(std::move(x));
    sy.push_back(std::move(y));
  };
  double fastest = -1;
  formats::ClipFile fast;
  for (const auto& path : o.files) {
    formats::ClipFile f = formats::readClipOutput(path);
    const double speed = recordedParameters(path, f).value("speed", 1.0);  // checked: a number > 0 when present
    add(f.result, f.result.zmp_reference, speed, "reference", false);
    if (speed > fastest) fastest = speed, fast = std::move(f);
  }
  if (fastest > 0) add(fast.result, fast.result.zmp_output, fastest, "filtered", true);
  const fs::path dir = fs::path(o.overlay).parent_path();
  if (!dir.empty()) fs::create_directories(dir);
  formats::writeFileAtomic(o.overlay + "_x.svg", formats::overlayFigure("reference ZMP x at each speed",
                                                                        "clip time (s, 0 = first frame)", "x (m)", sx));
  formats::writeFileAtomic(o.overlay + "_y.svg", formats::overlayFigure("reference ZMP y at each speed",
                                                                        "clip time (s, 0 = first frame)", "y (m)", sy));
  std::cout << "overlay: " << o.overlay << "_x.svg, " << o.overlay << "_y.svg\n";
}

int report_one(const std::string& path, const ReportOptions& o) {
  const ReopenedClip c = reopenClip(path, o.robot, o.friction);
  formats::checkSnapshotTimes(c.file.result, o.snapshot_times);  // before anything is rewritten
  rewriteOutputs(c, false, o.snapshot_times);
  if (!o.figures.empty()) {
    fs::create_directories(o.figures);
    const std::string stem = fs::path(path).stem().string();
    const verify::Verification* v = c.file.verification ? &*c.file.verification : nullptr;
    const verify::ClosedLoopResult* cl = c.file.closed_loop ? &*c.file.closed_loop : nullptr;
    for (const auto& [id, svg] :
         formats::reportFigures(c.robot, c.file.result, c.report.feasibility, v, cl, o.snapshot_times))
      formats::writeFileAtomic((fs::path(o.figures) / (stem + "." + id + ".svg")).string(), svg);
  }
  const fs::path base = fs::path(path).replace_extension("");
  std::cout << path << ": " << verdictName(c.report.feasibility.verdict) << " (report rewritten: " << base.string()
            << ".report.json, .html" << (o.figures.empty() ? "" : "; figures in " + o.figures) << ")\n";
  return c.report.feasibility.verdict == Verdict::Infeasible ? kInfeasible : kOk;
}

int run_report(const ReportOptions& o) {
  int rc = kOk;
  if (!o.overlay.empty()) {
    try {
      writeOverlay(o);
    } catch (const std::exception& e) {
      std::cerr << "mrac report: " << e.what() << "\n";
      return kBadInput;
    }
  }
  for (const auto& f : o.files) {
    try {
      const int r = report_one(f, o);
      if (r != kOk && rc == kOk) rc = r;
    } catch (const formats::OutputError& e) {
      std::cerr << "mrac report: " << e.what() << "\n";
      rc = kOutput;
    } catch (const formats::SnapshotError& e) {  // --snapshots outside this clip
      std::cerr << "mrac report: " << f << ": " << e.what() << "\n";
      if (rc == kOk) rc = kUsage;
    } catch (const std::exception& e) {
      std::cerr << "mrac report: " << e.what() << "\n";
      rc = kBadInput;
    }
  }
  return rc;
}
}  // namespace

void setup_report(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<ReportOptions>();
  CLI::App* sub = app.add_subcommand("report", "Regenerate the feasibility report (JSON, HTML) of output files");
  sub->add_option("files", opt->files, "Output files (.h5) written by mrac run or batch")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--robot", opt->robot, "Robot to use instead of the recorded one");
  sub->add_option("--friction", opt->friction, "Friction coefficient for the verdict (default: the recorded one)")
      ->check(bounded(0.01, 5, "", "a foot without friction cannot carry any horizontal force",
                      "no sole on a floor grips five times its load", false, "the recorded one"));
  sub->add_option("--figures", opt->figures, "Also write every plot as <name>.<plot>.svg into this folder");
  sub->add_option("--overlay", opt->overlay,
                  "Also plot the reference ZMP of all files in one figure: PREFIX_x.svg, PREFIX_y.svg (a speed study)");
  sub->add_option_function<std::string>(
         "--snapshots",
         [opt](const std::string& spec) {
           opt->snapshot_times = formats::parseSnapshotTimes(spec, kMaxSnapshots, kMaxSnapshotsWhy);
         },
         "Times of the robot snapshots (s): T1,T2,... or T0:T1:N, at most " + std::to_string(kMaxSnapshots) +
             " (default: around the largest torso modification)")
      ->check([](const std::string& spec) {
        try {
          formats::parseSnapshotTimes(spec, kMaxSnapshots, kMaxSnapshotsWhy);
          return std::string();
        } catch (const formats::SnapshotError& e) {
          return std::string(e.what());
        }
      });
  sub->footer(
      "Examples:\n  mrac report out/demo_reach_wave.h5\n  mrac report out/*.h5 --friction 0.5\n"
      "  mrac report out/demo_reach_wave.h5 --figures docs/figures\n"
      "  mrac report out/demo_reach_wave.h5 --figures fig --snapshots 5:7:8");
  sub->callback([opt, &exit_code]() { exit_code = run_report(*opt); });
}

}  // namespace mrac::tool
