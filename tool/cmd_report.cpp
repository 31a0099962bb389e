// mrac report: regenerate the feasibility report (JSON and HTML) of an output file.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "clip_file.hpp"
#include "commands.hpp"
#include "mrac/formats/hdf5_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/report_writer.hpp"
#include "mrac/formats/robot_loader.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
struct ReportOptions {
  std::vector<std::string> files;
  std::string robot;  // overrides the recorded robot config
  double friction = 0;
  std::string figures;  // folder for the plots as SVG files
};

int report_one(const std::string& path, const ReportOptions& o) {
  const ReopenedClip c = reopenClip(path, o.robot, o.friction);
  rewriteOutputs(c, false);
  if (!o.figures.empty()) {
    fs::create_directories(o.figures);
    const std::string stem = fs::path(path).stem().string();
    const verify::Verification* v = c.file.verification ? &*c.file.verification : nullptr;
    for (const auto& [id, svg] : formats::reportFigures(c.robot, c.file.result, c.report, v))
      formats::writeFileAtomic((fs::path(o.figures) / (stem + "." + id + ".svg")).string(), svg);
  }
  const fs::path base = fs::path(path).replace_extension("");
  std::cout << path << ": " << verdictName(c.report.verdict) << " (report rewritten: " << base.string() << ".report.json, .html"
            << (o.figures.empty() ? "" : "; figures in " + o.figures) << ")\n";
  return c.report.verdict == Verdict::Infeasible ? kInfeasible : kOk;
}

int run_report(const ReportOptions& o) {
  int rc = kOk;
  for (const auto& f : o.files) {
    try {
      const int r = report_one(f, o);
      if (r != kOk && rc == kOk) rc = r;
    } catch (const formats::OutputError& e) {
      std::cerr << "mrac report: " << e.what() << "\n";
      rc = kOutput;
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
  sub->add_option("files", opt->files, "Output files (.h5) written by mrac run or batch")->required()->check(CLI::ExistingFile);
  sub->add_option("--robot", opt->robot, "Robot to use instead of the recorded one");
  sub->add_option("--friction", opt->friction, "Friction coefficient for the verdict (default: the recorded one)");
  sub->add_option("--figures", opt->figures, "Also write every plot as <name>.<plot>.svg into this folder");
  sub->footer("Examples:\n  mrac report out/demo_reach_wave.h5\n  mrac report out/*.h5 --friction 0.5\n"
              "  mrac report out/demo_reach_wave.h5 --figures docs/figures");
  sub->callback([opt, &exit_code]() { exit_code = run_report(*opt); });
}

}  // namespace mrac::tool
