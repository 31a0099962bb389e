// mrac batch: a whole library of clips (folders, files, or manifest files listing clips), in parallel,
// resumable, a bad clip reported and skipped, a summary table and an index page at the end.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "batch_summary.hpp"
#include "commands.hpp"
#include "flag_bounds.hpp"
#include "folder_lock.hpp"
#include "mrac/formats/atomic_file.hpp"
#include "mrac/formats/clip_reader.hpp"
#include "mrac/formats/hdf5_writer.hpp"
#include "mrac/formats/html_report.hpp"
#include "mrac/formats/regular_file.hpp"
#include "mrac/formats/report_reader.hpp"
#include "mrac/formats/robot_loader.hpp"
#include "mrac/formats/row_spill_file.hpp"
#include "mrac/formats/sha256.hpp"
#include "mujoco_log.hpp"
#include "run_settings.hpp"
#include "slurm_jobs.hpp"

namespace mrac::tool {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {

struct BatchOptions {
  std::vector<std::string> inputs;
  std::string out;
  int jobs = 1;
  bool jobs_over_cores = false;
  std::string shard;  // --shard K/N (docs/cluster.md)
  SlurmOptions slurm;  // --slurm: the sbatch scripts instead of the clips
  RunSettings settings;
};

struct ClipJob {
  std::string path, name;
  std::string key;  // what its shard is drawn from: its path relative to the folder given, or as listed
  std::string error;  // set when the clip cannot be looked at (a broken or looping symbolic link)
};

struct SkippedFile {
  std::string path, reason;
};

struct Collected {
  std::vector<ClipJob> jobs;
  std::vector<SkippedFile> skipped;  // files in the folders that are not clips, folders not searched twice
};

void fillFromReport(const formats::ReportDigest& d, ClipRecord& r) {
  r.verdict = d.verdict;
  r.summary = d.reasons.empty() ? std::string() : d.reasons.front();
  r.sim = d.simulated;
  r.tasks = d.tasks;
  r.robot = d.robot;
  r.steps = d.steps;
  r.duration = d.duration;
  r.usable = d.usable;
  r.reference_time_outside = d.reference_time_outside;
  r.max_torso_shift = d.max_torso_shift;
  r.peak_torque = d.peak_torque;
}

std::string flatName(const fs::path& rel) {
  std::string s = rel.parent_path().string();
  std::string stem = rel.stem().string();
  std::string out = s.empty() ? stem : s + "/" + stem;
  for (char& c : out)
    if (c == '/' || c == '\\' || c == ' ') c = '_';
  return out;
}

std::string lowerExtension(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// The reason a file in a folder is skipped: the extensions read (mrac formats lists them).
std::string notAClip() {
  std::string e;
  for (const formats::ClipFormat& f : formats::clipFormats()) e += std::string(e.empty() ? "" : ", ") + f.extension;
  return "not a clip (" + e + ": mrac formats)";
}

// A folder, searched recursively: symbolic links to folders are followed, each folder (by its
// canonical path) searched once, so a link loop ends; outputs are named from the path relative to
// the folder as given, never from a link's target. A link that is broken or loops is a bad clip when
// its name is a clip's, a skipped file otherwise.
void collectFolder(const fs::path& root, const fs::path& out, Collected& c) {
  struct Found {
    fs::path rel, path;
    std::string error;
  };
  std::vector<Found> clips;
  std::set<fs::path> searched;
  std::error_code ec;
  searched.insert(fs::canonical(root, ec));
  std::vector<std::pair<fs::path, fs::path>> stack{{root, fs::path()}};  // folder, its path relative to root
  while (!stack.empty()) {
    const auto [dir, rel] = stack.back();
    stack.pop_back();
    std::vector<fs::path> entries;
    fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
    for (; !ec && it != fs::directory_iterator(); it.increment(ec)) entries.push_back(it->path());
    if (ec) c.skipped.push_back({dir.string(), "cannot list the folder: " + ec.message()});
    std::sort(entries.begin(), entries.end());
    std::vector<std::pair<fs::path, fs::path>> folders;
    for (const fs::path& p : entries) {
      const fs::path r = rel / p.filename();
      struct stat st {};
      if (::stat(p.c_str(), &st) != 0) {  // a broken link or a link loop
        const std::string reason = formats::notRegularFileReason(p.string());
        if (formats::isClipFile(p.string()))
          clips.push_back({r, p, p.string() + ": " + reason});
        else
          c.skipped.push_back({p.string(), reason});
      } else if (S_ISDIR(st.st_mode)) {
        const fs::path canon = fs::canonical(p, ec);
        if (ec) {
          c.skipped.push_back({p.string(), "cannot resolve the folder: " + ec.message()});
        } else if (canon == fs::weakly_canonical(out, ec)) {
          // the output folder, inside the input: not searched, not listed
        } else if (!searched.insert(canon).second) {
          c.skipped.push_back({p.string(), "a folder already searched (a symbolic link to it, or a link loop)"});
        } else {
          folders.push_back({p, r});
        }
        ec.clear();
      } else if (formats::isClipFile(p.string())) {
        clips.push_back({r, p, ""});  // a FIFO or device named .bvh fails as a clip, with the reason
      } else if (lowerExtension(p) != ".asf") {  // skeletons of the AMC clips beside them
        c.skipped.push_back({p.string(), notAClip()});
      }
    }
    for (auto f = folders.rbegin(); f != folders.rend(); ++f) stack.push_back(*f);
  }
  std::sort(clips.begin(), clips.end(), [](const Found& a, const Found& b) { return a.rel < b.rel; });
  for (const Found& f : clips) c.jobs.push_back({f.path.string(), flatName(f.rel), f.rel.generic_string(), f.error});
}

// Clips from the inputs, in a stable order, with unique output names.
Collected collect(const std::vector<std::string>& inputs, const std::string& out) {
  Collected c;
  auto add = [&](const fs::path& p, const std::string& key) {
    c.jobs.push_back({p.string(), flatName(p.filename()), key, ""});
  };
  for (const auto& in : inputs) {
    const fs::path p(in);
    struct stat st {};
    const bool exists = ::stat(in.c_str(), &st) == 0;
    if (exists && S_ISDIR(st.st_mode)) {
      collectFolder(p, out, c);
    } else if (formats::isClipFile(in)) {
      add(p, in);  // checked when its turn comes: a bad clip does not stop the batch
    } else if (exists) {  // a manifest: one clip per line, '#' comments
      constexpr size_t kMaxManifest = 64u << 20;
      std::string text, error;
      if (!formats::readRegularFile(in, kMaxManifest, text, error))
        throw std::runtime_error(in + ": cannot read the manifest: " + error);
      std::istringstream m(text);
      std::string line;
      while (std::getline(m, line)) {
        const size_t a = line.find_first_not_of(" \t\r");
        if (a == std::string::npos || line[a] == '#') continue;
        const size_t b = line.find_last_not_of(" \t\r");
        const std::string listed = line.substr(a, b - a + 1);
        fs::path clip = listed;
        if (clip.is_relative()) clip = p.parent_path() / clip;
        add(clip, listed);
      }
    } else {
      throw std::runtime_error(in + ": " + formats::notRegularFileReason(in));
    }
  }
  std::map<std::string, int> seen;
  for (auto& j : c.jobs) {
    const int n = seen[j.name]++;
    if (n > 0) j.name += "_" + std::to_string(n + 1);
  }
  return c;
}

// Temporaries of earlier runs whose process has ended (outputs are written as NAME.EXT.tmp-PID, then
// renamed): a live process's (another `mrac run` into this folder) are left alone.
// A shard (`only`: the final names of its outputs) removes only its own: the others' may be written on
// other hosts, where a PID means nothing here.
void removeDeadTemporaries(const std::string& out, const std::set<std::string>* only = nullptr) {
  std::error_code ec;
  for (fs::directory_iterator it(out, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string file = it->path().filename().string();
    const long pid = formats::temporaryOwner(file);
    if (only && (pid <= 0 || !only->count(file.substr(0, file.rfind(".tmp-"))))) continue;
    if (pid > 0 && pid != ::getpid() && formats::processIsDead(pid)) fs::remove(it->path(), ec), ec.clear();
  }
}

// The clips of shard K/N of the library (all of them without --shard), and their positions in it.
std::vector<ClipJob> shardJobs(const std::vector<ClipJob>& all, const std::optional<Shard>& shard,
                               std::vector<size_t>& positions) {
  std::vector<ClipJob> jobs;
  for (size_t i = 0; i < all.size(); ++i)
    if (!shard || shardOfClip(all[i].key, shard->n) == shard->k) {
      jobs.push_back(all[i]);
      positions.push_back(i);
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
  std::optional<Shard> shard;
  try {
    if (!o.shard.empty()) shard = parseShard(o.shard);
    if (shard && o.slurm.enabled) throw std::invalid_argument("--shard and --slurm: --slurm writes the shards' jobs");
  } catch (const std::invalid_argument& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kUsage;
  }
  const std::string who = shard ? "mrac batch (shard " + o.shard + ")" : "mrac batch";
  Collected collected;
  Robot robot;
  try {
    collected = collect(o.inputs, o.out);
    robot = formats::loadRobot(s.robot, s.urdf);
    resolveRobotDefaults(o.settings, robot);
    loadSkeletonMap(o.settings);
    loadBodyModel(o.settings);
    if (!s.body_model.empty()) {  // the body model in a folder of .npz motions is no clip
      std::error_code ec;
      const fs::path model = fs::weakly_canonical(s.body_model, ec);
      auto& jobs = collected.jobs;
      for (auto j = jobs.begin(); j != jobs.end();) {
        std::error_code e2;
        if (!ec && fs::weakly_canonical(j->path, e2) == model && !e2) {
          collected.skipped.push_back({j->path, "the body model (--body-model), not a clip"});
          j = jobs.erase(j);
        } else {
          ++j;
        }
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kBadInput;
  }
  if (o.slurm.enabled) {  // the tasks' options checked here, not in every task
    try {
      validateFilterOptions(robot, pipelineOptions(s).filter);
    } catch (const std::invalid_argument& e) {
      std::cerr << "mrac batch: " << e.what() << "\n";
      return kUsage;
    }
    return writeSlurmJobs(sub, o.out, collected.jobs.size(), o.jobs, o.slurm);
  }
  std::vector<size_t> positions;  // of this batch's clips in the library's list
  const std::vector<ClipJob> jobs = shardJobs(collected.jobs, shard, positions);
  const std::string shard_summary = shard ? (fs::path(o.out) / shardSummaryName(*shard)).string() : std::string();
  try {  // before hours of computing: the folder exists, takes a file, and is this batch's alone
    formats::checkWritableFolder(o.out);
    // and refused beside a running `mrac run`; a shard's, beside the same shard (others write side by side)
    const std::string busy =
        shard ? lockShardOfFolder(o.out, shard->k, shard->n) : lockOutputFolder(o.out, FolderLock::Exclusive);
    if (!busy.empty()) throw formats::OutputError(busy);
    if (shard) {
      std::set<std::string> mine{fs::path(shard_summary).filename().string()};
      for (const ClipJob& j : jobs) {
        const ClipPaths p = clipPaths(o.out, j.name, o.settings.exports);
        for (const std::string* f : {&p.h5, &p.report, &p.html, &p.csv, &p.json})
          mine.insert(fs::path(*f).filename().string());
        for (const std::string& f : p.exportFiles()) mine.insert(fs::path(f).filename().string());
      }
      removeDeadTemporaries(o.out, &mine);
      // An earlier summary of this shard goes: until this run ends, `mrac merge` finds the shard missing.
      std::error_code ec;
      if (fs::remove(shard_summary, ec); ec)
        throw formats::OutputError(formats::withSystemReason(shard_summary + ": cannot remove", ec.value()));
    } else {
      removeDeadTemporaries(o.out);
    }
    keepMujocoLogIn(o.out);
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    return kOutput;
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
  std::atomic<bool> output_failed{false};  // a write failed (disk full): the batch stops
  std::mutex log_mutex;
  const bool tty = ::isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

  auto work = [&]() {
    for (size_t k; !output_failed && (k = next++) < jobs.size();) {
      const ClipJob& job = jobs[k];
      ClipRecord& rec = records[k];
      rec.path = job.path;
      rec.name = job.name;
      const auto c0 = std::chrono::steady_clock::now();
      try {
        if (!job.error.empty()) throw std::runtime_error(job.error);
        // Before hashing: a device or a FIFO named in a manifest would never end (or never open).
        if (const std::string why = formats::notRegularFileReason(job.path); !why.empty())
          throw std::runtime_error(job.path + ": " + why);
        const ClipPaths paths = clipPaths(o.out, job.name, s.exports);
        ClipInputs in{job.path, formats::sha256File(job.path), params, params_sha};
        if (outputsMatch(paths, in)) {
          rec.status = "skipped";
          ++skipped;
        } else {
          formats::ClipReadOptions ro = clipReadOptions(s);  // the frames to an unnamed file (issue 18)
          ro.frame_spill = formats::fileRowSpills(fs::path(paths.h5).parent_path().string(), "the clip's frames");
          const SkeletonMotion motion = formats::readClip(job.path, ro);
          checkClipWorkload(motion, s);  // its work under its ceilings (else the clip fails, the batch goes on)
          try {  // its disk (else the clip fails and the batch goes on: a shorter clip may still fit)
            checkFreeSpace(fs::path(paths.h5).parent_path().string(), clipDiskNeed(motion, robot, s), job.path);
          } catch (const formats::OutputError& e) {
            throw std::runtime_error(e.what());
          }
          PipelineOptions po = popt;
          streamRecord(po, paths.h5, robot, s);  // the record to the .h5's temporary (issue 18)
          const ClipOutput out = processMotion(robot, motion, po);
          std::optional<verify::Verification> v;
          if (s.verify) v = verifyClip(s.robot, s.urdf, robot, out.result, s.sim, s.friction);
          writeClipOutputs(paths, robot, out, in, s, v ? &*v : nullptr);
          rec.status = "done";
          rec.frames = motion.num_frames;
          frames += motion.num_frames;
        }
        // The row from the report, for a clip done now as for one done before.
        fillFromReport(formats::readReportDigest(paths.report), rec);
      } catch (const formats::OutputError& e) {
        rec.status = "failed";
        rec.verdict.clear();
        rec.summary = e.what();
        ++failed;
        output_failed = true;
      } catch (const std::exception& e) {
        rec.status = "failed";
        rec.verdict.clear();
        rec.summary = e.what();
        ++failed;
      }
      rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      const size_t done = ++finished;
      if (!tty) {
        std::lock_guard<std::mutex> lock(log_mutex);
        std::cerr << "[" << done << "/" << jobs.size() << "] " << rec.name << ": "
                  << (rec.status == "failed" ? "FAILED: " + rec.summary
                                             : rec.verdict + (rec.status == "skipped" ? " (up to date)" : ""))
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
        std::fprintf(stderr, "\r[%s%s] %zu/%zu clips, %zu failed, %.0f frames/s, ETA %s   ",
                     std::string(fill, '#').c_str(), std::string(width - fill, ' ').c_str(), d, jobs.size(),
                     failed.load(), fps, fmtTime(eta).c_str());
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
  for (ClipRecord& r : records)  // clips not started after a write failed
    if (r.status.empty()) {
      r.status = "not_started";
      r.summary = "not started: an output could not be written";
    }

  // Summary table (CSV and JSON, the same fields) and index page; a shard's, for `mrac merge`.
  SummaryHead head{robot.model.name, formats::robotConfigPath(s.robot), params, params_sha, o.inputs};
  for (const auto& f : collected.skipped) head.skipped_files.push_back({{"path", f.path}, {"reason", f.reason}});
  const SummaryCounts counts = countRecords(records);
  const size_t not_started = counts.not_started;
  std::map<std::string, size_t> verdicts = counts.verdicts;
  bool summary_written = true;
  try {
    if (shard) {
      ordered_json j = summaryJson(head, records);
      j["shard"] = {{"k", shard->k},
                    {"n", shard->n},
                    {"out", o.out},
                    {"library_clips", collected.jobs.size()},
                    {"positions", positions}};
      formats::writeFileAtomic(shard_summary, j.dump(2, ' ', false, ordered_json::error_handler_t::replace) + "\n");
    } else {
      writeSummaryFiles(o.out, o.out, head, records);
    }
  } catch (const std::exception& e) {
    std::cerr << "mrac batch: " << e.what() << "\n";
    summary_written = false;
  }
  for (const auto& r : records)
    if (r.status == "failed") std::cerr << "  failed: " << r.path << ": " << r.summary << "\n";
  constexpr size_t kListed = 20;
  for (size_t i = 0; i < collected.skipped.size() && i < kListed; ++i)
    std::cerr << "  skipped: " << collected.skipped[i].path << ": " << collected.skipped[i].reason << "\n";
  if (collected.skipped.size() > kListed)
    std::cerr << "  ... and " << collected.skipped.size() - kListed << " more skipped files (listed in summary.json)\n";
  const double t = elapsed();
  // The last line: what happened to every clip.
  std::cerr << who << ": " << jobs.size() << " clips (" << skipped << " up to date, " << failed << " failed"
            << (not_started ? ", " + std::to_string(not_started) + " not started" : std::string()) << ") in " << t
            << " s, " << (t > 0 ? frames / t : 0) << " mocap frames/s; " << verdicts["feasible_as_is"]
            << " feasible as is, " << verdicts["feasible_after_filtering"] << " feasible after filtering, "
            << verdicts["infeasible"] << " infeasible, " << verdicts["failed"] << " failed; "
            << collected.skipped.size() << " other files skipped"
            << (summary_written ? "; summary in " + (shard ? shard_summary : (fs::path(o.out) / "summary.csv").string())
                                : std::string())
            << "\n";
  if (output_failed || !summary_written) return kOutput;
  return failed > 0 ? kClipsFailed : kOk;
}
}  // namespace

void setup_batch(CLI::App& app, int& exit_code) {
  auto opt = std::make_shared<BatchOptions>();
  CLI::App* sub = app.add_subcommand("batch", "A whole library of clips in parallel, resumable, with a summary");
  sub->add_option("inputs", opt->inputs, "Folders (searched recursively for .bvh/.amc), clips, or manifest files")
      ->required();
  sub->add_option("-o,--out", opt->out, "Output folder")->required();
  sub->add_option("-j,--jobs", opt->jobs, "Clips processed in parallel (at most the cores, unless --jobs-over-cores)")
      ->capture_default_str()
      ->transform(bounded(1, 256, "", "at least one clip is processed at a time",
                          "each job holds a whole clip in memory (100 MB per minute of clip)", true));
  sub->add_flag("--jobs-over-cores", opt->jobs_over_cores, "Run --jobs clips at once even beyond the machine's cores");
  sub->add_option("--shard", opt->shard,
                  "K/N: only the clips of shard K of N (drawn from a hash of each clip's path), its summary in "
                  "<out>/summary.shard-K-of-N.json for mrac merge; shards run side by side into one folder");
  addSlurmFlags(sub, opt->slurm);
  addRunFlags(sub, opt->settings);
  sub->footer(
      "Clips whose outputs exist for the same input and parameters are skipped (resume after an interruption).\n"
      "Folders are searched recursively, following links (each folder once); files that are not clips are listed.\n"
      "One batch per output folder: a second one on the same folder is refused (exit 4), as is a folder that\n"
      "takes no file; a write error (disk full) stops the batch (exit 4).\n"
      "A clip that cannot be read or processed is reported and the batch goes on; the exit status is then 7 (the\n"
      "counts are on the last line and in the summary). Writes <out>/summary.csv, summary.json and index.html.\n"
      "The shards of one batch (--shard K/N) write side by side into one folder, each its summary.shard-K-of-N.json,\n"
      "joined by mrac merge; --slurm writes them as a Slurm array and a merge job (docs/cluster.md).\n\n"
      "Examples:\n"
      "  mrac batch ~/cmu-mocap -o out/ --jobs 2\n"
      "  mrac batch clips.txt -o out/ --robot h1\n"
      "  mrac batch ~/cmu-mocap -o out/ --shard 3/8          (then: mrac merge out/)\n"
      "  mrac batch ~/cmu-mocap -o out/ --slurm --array-size 64 --sbatch-option=--time=2:00:00 --submit");
  sub->callback([opt, sub, &exit_code]() { exit_code = run_batch(sub, *opt); });
}

}  // namespace mrac::tool
