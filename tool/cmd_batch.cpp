// mrac batch: a whole library of clips (folders, files, or manifest files listing clips), in parallel,
// resumable, a bad clip reported and skipped, a summary table and an index page at the end.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/sha256.hpp"
#include "flag_bounds.hpp"
#include "run_settings.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct BatchOptions {
  std::vector<std::string> inputs;
  std::string out;
  int jobs = 1;
  bool jobs_over_cores = false;
  RunSettings settings;
};

struct ClipJob {
  std::string path, name;
};

struct ClipRecord {
  std::string path, name;
  std::string status;  // done | skipped | failed
  Verdict verdict = Verdict::FeasibleAsIs;
  std::string summary;
  std::string sim;  // MuJoCo verdict of the filtered output (--verify), else empty
  std::string tasks;  // the task mode used (whole-body | upper-body)
  int frames = 0;
  double seconds = 0, reference_time_outside = 0, max_torso_shift = 0, peak_torque = 0;
};

std::string flatName(const fs::path& rel) {
  std::string s = rel.parent_path().string();
  std::string stem = rel.stem().string();
  std::string out = s.empty() ? stem : s + "/" + stem;
  for (char& c : out)
    if (c == '/' || c == '\\' || c == ' ') c = '_';
  return out;
}

// Clips from the inputs, in a stable order, with unique output names.
std::vector<ClipJob> collect(const std::vector<std::string>& inputs) {
  std::vector<ClipJob> jobs;
  auto add = [&](const fs::path& p, const fs::path& root) {
    const fs::path rel = root.empty() ? p.filename() : fs::relative(p, root);
    jobs.push_back({p.string(), flatName(rel)});
  };
  for (const auto& in : inputs) {
    const fs::path p(in);
    if (fs::is_directory(p)) {
      std::vector<fs::path> found;
      for (const auto& e : fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied))
        if (e.is_regular_file() && formats::isClipFile(e.path().string())) found.push_back(e.path());
      std::sort(found.begin(), found.end());
      for (const auto& f : found) add(f, p);
    } else if (formats::isClipFile(in)) {
      add(p, {});
    } else if (fs::is_regular_file(p)) {  // a manifest: one clip per line, '#' comments
      std::ifstream m(in);
      std::string line;
      while (std::getline(m, line)) {
        const size_t a = line.find_first_not_of(" \t\r");
        if (a == std::string::npos || line[a] == '#') continue;
        const size_t b = line.find_last_not_of(" \t\r");
        fs::path c = line.substr(a, b - a + 1);
        if (c.is_relative()) c = p.parent_path() / c;
        add(c, {});
      }
    } else {
      throw std::runtime_error(in + ": no such file or folder");
    }
  }
  std::map<std::string, int> seen;
  for (auto& j : jobs) {
    const int n = seen[j.name]++;
    if (n > 0) j.name += "_" + std::to_string(n + 1);
  }
  return jobs;
}

std::string fmtTime(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%d:%02d", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  return b;
}

int run_batch(CLI::App* sub, BatchOptions& o) {
  try {
    applyParamsFile(sub, o.settings);
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kUsage;
  }
  const RunSettings& s = o.settings;
  std::vector<ClipJob> jobs;
  Robot robot;
  try {
    jobs = collect(o.inputs);
    robot = formats::loadRobot(s.robot, s.urdf);
    fs::create_directories(o.out);
    // Temporaries of an interrupted earlier batch (outputs are written as NAME.tmp-PID, then renamed).
    for (const auto& e : fs::directory_iterator(o.out))
      if (e.is_regular_file() && e.path().filename().string().find(".tmp-") != std::string::npos) fs::remove(e.path());
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kBadInput;
  }
  const std::string params = settingsJson(s), params_sha = formats::sha256Hex(params);
  const PipelineOptions popt = pipelineOptions(s);
  try {  // options the robot makes invalid (a margin of half its foot) are a usage error, before any clip
    validateFilterOptions(robot, popt.filter);
  } catch (const std::invalid_argument& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kUsage;
  }
  std::vector<ClipRecord> records(jobs.size());
  std::atomic<size_t> next{0}, finished{0}, failed{0}, skipped{0};
  std::atomic<long> frames{0};
  std::mutex log_mutex;
  const bool tty = ::isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

  auto work = [&]() {
    for (size_t k; (k = next++) < jobs.size();) {
      const ClipJob& job = jobs[k];
      ClipRecord& rec = records[k];
      rec.path = job.path;
      rec.name = job.name;
      const auto c0 = std::chrono::steady_clock::now();
      try {
        const ClipPaths paths = clipPaths(o.out, job.name);
        ClipInputs in{job.path, formats::sha256File(job.path), params, params_sha};
        if (outputsMatch(paths, in)) {
          rec.status = "skipped";
          std::ifstream rf(paths.report);
          const json j = json::parse(rf);
          const std::string v = j.value("verdict", "");
          rec.verdict = v == "infeasible" ? Verdict::Infeasible : v == "feasible_after_filtering" ? Verdict::FeasibleAfterFiltering : Verdict::FeasibleAsIs;
          rec.summary = "up to date";
          if (j.contains("verify")) rec.sim = j["verify"]["filtered"].value("verdict", "");
          if (j.contains("tasks") && j["tasks"].is_object()) rec.tasks = j["tasks"].value("mode", "");
          ++skipped;
        } else {
          const SkeletonMotion motion = formats::readClip(job.path, clipReadOptions(s));
          checkClipWorkload(motion, s);  // its work under its ceilings (else the clip fails, the batch goes on)
          const ClipOutput out = processMotion(robot, motion, popt);
          std::optional<verify::Verification> v;
          if (s.verify) {
            v = verifyClip(s.robot, s.urdf, robot, out.result, s.sim, s.friction);
            rec.sim = verify::replayVerdictName(v->filtered.verdict);
          }
          writeClipOutputs(paths, robot, out, in, s, v ? &*v : nullptr);
          rec.status = "done";
          rec.verdict = out.report.verdict;
          rec.tasks = out.report.tasks;
          rec.summary = out.report.reasons.empty() ? "" : out.report.reasons.front();
          rec.frames = motion.num_frames;
          rec.reference_time_outside = out.report.reference_time_outside;
          rec.max_torso_shift = out.report.max_torso_shift;
          rec.peak_torque = out.report.peak.torque;
          frames += motion.num_frames;
        }
      } catch (const std::exception& e) {
        rec.status = "failed";
        rec.summary = e.what();
        ++failed;
      }
      rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      const size_t done = ++finished;
      if (!tty) {
        std::lock_guard<std::mutex> lock(log_mutex);
        std::cerr << "[" << done << "/" << jobs.size() << "] " << rec.name << ": "
                  << (rec.status == "failed" ? "FAILED: " + rec.summary
                                             : std::string(verdictName(rec.verdict)) + (rec.status == "skipped" ? " (up to date)" : ""))
                  << " (" << rec.seconds << " s)\n";
      }
    }
  };
  std::atomic<bool> stop_progress{false};
  std::thread progress;
  if (tty) {
    progress = std::thread([&] {
      while (!stop_progress) {
        const double t = elapsed();
        const size_t d = finished;
        const double fps = t > 0 ? frames / t : 0;
        const double eta = d > skipped ? t / (d - skipped) * (jobs.size() - d) : 0;
        const int width = 30, fill = jobs.empty() ? width : static_cast<int>(width * d / jobs.size());
        std::fprintf(stderr, "\r[%s%s] %zu/%zu clips, %zu failed, %.0f frames/s, ETA %s   ", std::string(fill, '#').c_str(),
                     std::string(width - fill, ' ').c_str(), d, jobs.size(), failed.load(), fps, fmtTime(eta).c_str());
        for (int i = 0; i < 5 && !stop_progress; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      std::fprintf(stderr, "\n");
    });
  }
  std::vector<std::thread> pool;
  std::string jobs_warning;
  const int n = batchJobs(o.jobs, o.jobs_over_cores, jobs.size(), &jobs_warning);
  if (!jobs_warning.empty()) std::cerr << "mrac batch: " << jobs_warning << "\n";
  for (int i = 0; i < n; ++i) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  stop_progress = true;
  if (progress.joinable()) progress.join();

  // Summary table (CSV and JSON) and index page.
  json summary = json::array();
  std::ostringstream csv;
  csv << "name,clip,status,verdict,sim_verdict,tasks,frames,seconds,reference_time_outside_s,max_torso_shift_m,peak_torque_use,summary\n";
  std::vector<formats::IndexEntry> index;
  for (const auto& r : records) {
    const std::string verdict = r.status == "failed" ? "" : verdictName(r.verdict);
    std::string text = r.summary;
    std::replace(text.begin(), text.end(), '"', '\'');
    std::replace(text.begin(), text.end(), '\n', ' ');
    csv << r.name << ",\"" << r.path << "\"," << r.status << "," << verdict << "," << r.sim << "," << r.tasks << "," << r.frames << "," << r.seconds << ","
        << r.reference_time_outside << "," << r.max_torso_shift << "," << r.peak_torque << ",\"" << text << "\"\n";
    summary.push_back({{"name", r.name}, {"clip", r.path}, {"status", r.status}, {"verdict", verdict}, {"sim_verdict", r.sim}, {"tasks", r.tasks}, {"frames", r.frames},
                       {"seconds", r.seconds}, {"summary", r.summary}});
    index.push_back({r.name, r.status == "failed" ? "" : r.name + ".html", r.verdict, r.summary, r.status == "failed"});
  }
  try {
    formats::writeFileAtomic((fs::path(o.out) / "summary.csv").string(), csv.str());
    formats::writeFileAtomic((fs::path(o.out) / "summary.json").string(), summary.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
    formats::writeFileAtomic((fs::path(o.out) / "index.html").string(), formats::htmlIndex(index, "mrac batch: " + o.out));
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kOutput;
  }
  const double t = elapsed();
  std::cerr << "mrac batch: " << jobs.size() << " clips (" << skipped << " up to date, " << failed << " failed) in " << t
            << " s, " << (t > 0 ? frames / t : 0) << " mocap frames/s; summary in " << (fs::path(o.out) / "summary.csv").string()
            << "\n";
  for (const auto& r : records)
    if (r.status == "failed") std::cerr << "  failed: " << r.path << ": " << r.summary << "\n";
  return static_cast<int>(std::min<size_t>(failed, 125));
}
}  // namespace

void setup_batch(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<BatchOptions>();
  CLI::App* sub = app.add_subcommand("batch", "A whole library of clips in parallel, resumable, with a summary");
  sub->add_option("inputs", opt->inputs, "Folders (searched recursively for .bvh/.amc), clips, or manifest files")->required();
  sub->add_option("-o,--out", opt->out, "Output folder")->required();
  sub->add_option("-j,--jobs", opt->jobs, "Clips processed in parallel (at most the cores, unless --jobs-over-cores)")
      ->capture_default_str()
      ->transform(bounded(1, 256, "", "at least one clip is processed at a time",
                      "each job holds a whole clip in memory (100 MB per minute of clip)", true));
  sub->add_flag("--jobs-over-cores", opt->jobs_over_cores, "Run --jobs clips at once even beyond the machine's cores");
  addRunFlags(sub, opt->settings);
  sub->footer(
      "Clips whose outputs exist for the same input and parameters are skipped (resume after an interruption).\n"
      "A clip that cannot be read or processed is reported and the batch goes on. The exit status is the number\n"
      "of failed clips (at most 125). Writes <out>/summary.csv, summary.json and index.html.\n\n"
      "Examples:\n"
      "  mrac batch ~/cmu-mocap -o out/ --jobs 2\n"
      "  mrac batch clips.txt -o out/ --robot models/h1");
  sub->callback([opt, sub, &exit_code]() { exit_code = run_batch(sub, *opt); });
}

}  // namespace mrac::tool
