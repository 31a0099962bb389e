// Issue 15: `mrac batch --slurm` on a real single-node Slurm (Debian's slurm-wlm and munge), started by
// the test in a temporary folder, localhost only: munged, slurmctld and slurmd as the current user
// (root in CI), each a child of this process (killed with it: PR_SET_PDEATHSIG; killed by PID at the
// end, pass or fail). A 4-task array over corpus clips then the dependent merge: the merged summary is
// a local batch's, row for row (timings aside); one task cancelled mid-run (scancel), the merge naming
// it, the task resubmitted, another requeued mid-run (as preemption does): nothing lost or duplicated. Skipped with the
// reason where Slurm or the corpus is absent or Slurm does not start. ctest: label slurm, timeout 600 s
// (tests/CMakeLists.txt).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "batch_compare.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using mrac::test::fileText;
using mrac::test::shell;

// A program on the PATH, or in /usr/sbin (Debian's daemons, off a user's PATH); empty when absent.
std::string findProgram(const std::string& program) {
  std::string path;
  if (shell("command -v " + program, &path) == 0 && !path.empty()) return path.substr(0, path.find('\n'));
  const std::string sbin = "/usr/sbin/" + program;
  return ::access(sbin.c_str(), X_OK) == 0 ? sbin : std::string();
}

// A TCP port free now on 127.0.0.1 (the kernel's choice).
int freePort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

bool waitFor(const std::function<bool()>& done, double seconds, int step_ms = 100) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(step_ms));
  }
  return done();
}

// A private single-node Slurm: munged, slurmctld, slurmd in `dir`, on two free localhost ports.
class LocalSlurm {
 public:
  explicit LocalSlurm(const fs::path& dir) : dir_(dir) {}
  ~LocalSlurm() { stop(); }

  // Empty when the node is up (idle), else why not (the daemons' last log lines).
  std::string start() {
    fs::create_directories(dir_ / "state");
    fs::create_directories(dir_ / "spool");
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
    {  // munge's key: 1 KiB of random bytes, the owner's only
      std::ofstream key(dir_ / "munge.key", std::ios::binary);
      std::random_device rd;
      for (int i = 0; i < 1024; ++i) key.put(static_cast<char>(rd() & 0xff));
    }
    fs::permissions(dir_ / "munge.key", fs::perms::owner_read);
    const std::string d = dir_.string();
    launch({findProgram("munged"), "-F", "-f", "--key-file=" + d + "/munge.key", "--socket=" + d + "/munge.socket",
            "--pid-file=" + d + "/munged.pid", "--log-file=" + d + "/munged.log", "--seed-file=" + d + "/munged.seed"},
           dir_ / "munged.out");
    if (!waitFor([&] { return fs::exists(dir_ / "munge.socket"); }, 10))
      return "munged did not start: " + tail(dir_ / "munged.out");
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    std::string node = host;
    node = node.substr(0, node.find('.'));
    const passwd* pw = ::getpwuid(::getuid());
    const std::string user = pw ? pw->pw_name : "";
    std::ofstream(dir_ / "slurm.conf")
        << "ClusterName=mractest\nSlurmctldHost=" << node << "(127.0.0.1)\n"
        << (user.empty() ? "" : "SlurmUser=" + user + "\nSlurmdUser=" + user + "\n") << "SlurmctldPort=" << freePort()
        << "\nSlurmdPort=" << freePort() << "\nAuthType=auth/munge\nAuthInfo=socket=" << d
        << "/munge.socket\nCredType=cred/munge\nStateSaveLocation=" << d << "/state\nSlurmdSpoolDir=" << d
        << "/spool\nSlurmctldPidFile=" << d << "/slurmctld.pid\nSlurmdPidFile=" << d
        << "/slurmd.pid\nSlurmctldLogFile=" << d << "/slurmctld.log\nSlurmdLogFile=" << d
        << "/slurmd.log\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\n"
           "SelectTypeParameters=CR_Core\nReturnToService=2\nMpiDefault=none\nJobAcctGatherType=jobacct_gather/none\n"
           "AccountingStorageType=accounting_storage/none\nSwitchType=switch/none\nSchedulerType=sched/backfill\n"
           "KillWait=5\nMinJobAge=600\nNodeName="
        << node << " NodeAddr=127.0.0.1 CPUs=2 RealMemory=1000 State=UNKNOWN\nPartitionName=mrac Nodes=" << node
        << " Default=YES MaxTime=INFINITE State=UP\n";
    ::setenv("SLURM_CONF", (dir_ / "slurm.conf").c_str(), 1);  // for sbatch, squeue, scancel and the jobs
    launch({findProgram("slurmctld"), "-D", "-i"}, dir_ / "slurmctld.out");
    launch({findProgram("slurmd"), "-D"}, dir_ / "slurmd.out");
    std::string sinfo;
    if (!waitFor([&] { return shell("sinfo -h -o %T", &sinfo) == 0 && sinfo.find("idle") != std::string::npos; }, 30,
                 250))
      return "the node did not come up (sinfo: " + sinfo + "); slurmctld: " + tail(dir_ / "slurmctld.log") +
             tail(dir_ / "slurmctld.out") + "; slurmd: " + tail(dir_ / "slurmd.log") + tail(dir_ / "slurmd.out");
    return "";
  }

  // Cancels every job, then ends the daemons (by their PIDs), slurmd first.
  void stop() {
    if (pids_.empty()) return;
    shell("scancel --full --quiet -p mrac");
    waitFor(
        [] {
          std::string q;
          return shell("squeue -h", &q) != 0 || q.empty();
        },
        15);
    for (auto it = pids_.rbegin(); it != pids_.rend(); ++it) {
      ::kill(*it, SIGTERM);
      int status = 0;
      bool ended = false;
      for (int i = 0; i < 50 && !ended; ++i) {
        ended = ::waitpid(*it, &status, WNOHANG) == *it;
        if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      if (!ended) {
        ::kill(*it, SIGKILL);
        ::waitpid(*it, &status, 0);
      }
    }
    pids_.clear();
    ::unsetenv("SLURM_CONF");
  }

  // A job's state and exit code from slurmctld (kept MinJobAge after it ends), e.g. "COMPLETED 0:0".
  static std::string jobState(const std::string& id) {
    std::string out;
    shell("scontrol show job " + id, &out);
    std::smatch s, e;
    std::regex_search(out, s, std::regex("JobState=(\\S+)"));
    std::regex_search(out, e, std::regex("ExitCode=(\\S+)"));
    return (s.size() > 1 ? s[1].str() : "?") + " " + (e.size() > 1 ? e[1].str() : "?");
  }
  // Waits until the jobs (ids, or array ids) are neither pending nor running.
  static bool waitJobs(const std::string& ids, double seconds) {
    return waitFor(
        [&] {
          std::string q;
          return shell("squeue -h -j " + ids, &q) == 0 && q.find_first_not_of(" \n") == std::string::npos;
        },
        seconds, 200);
  }

 private:
  void launch(const std::vector<std::string>& argv, const fs::path& log) {
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the test killed (ctest's timeout): the daemon too
      if (::getppid() != parent) _exit(1);
      ::setpgid(0, 0);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      _exit(127);
    }
    pids_.push_back(pid);
  }
  static std::string tail(const fs::path& p) {
    const std::string t = fileText(p);
    return t.size() > 600 ? "..." + t.substr(t.size() - 600) : t;
  }

  fs::path dir_;
  std::vector<pid_t> pids_;
};

std::string runMrac(const std::string& args, int* rc) {
  std::string out;
  *rc = shell(std::string(MRAC_BINARY) + " " + args, &out);
  return out;
}

// "mrac: array job 12 (shards 1-4), merge job 13" → {12, 13}.
std::pair<std::string, std::string> submittedJobs(const std::string& log) {
  std::smatch m;
  if (!std::regex_search(log, m, std::regex("array job ([0-9]+) \\(shards 1-[0-9]+\\), merge job ([0-9]+)"))) return {};
  return {m[1], m[2]};
}

// `resumed`: the clips done before a task was cancelled are up to date ("skipped") in the merged summary,
// "done" in the uninterrupted local batch; the rest the same.
void expectSameSummary(const fs::path& merged, const fs::path& local, bool resumed = false) {
  using mrac::test::asIfAllDone;
  const auto csv = mrac::test::csvWithoutSeconds(merged / "summary.csv");
  const auto json = mrac::test::jsonWithoutSeconds(merged / "summary.json");
  EXPECT_EQ(resumed ? asIfAllDone(csv) : csv, mrac::test::csvWithoutSeconds(local / "summary.csv"));
  EXPECT_EQ(resumed ? asIfAllDone(json) : json, mrac::test::jsonWithoutSeconds(local / "summary.json"));
  EXPECT_EQ(mrac::test::textReplacing(merged / "index.html", merged.string(), "OUT"),
            mrac::test::textReplacing(local / "index.html", local.string(), "OUT"));
}

}  // namespace

TEST(Slurm, ShardedBatchOnASingleNodeSlurmMergesLikeOneMachineAndSurvivesCancelledAndRequeuedTasks) {
  MRAC_REQUIRE_CORPUS(corpus);
  for (const char* p : {"munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "scontrol", "sinfo"})
    if (findProgram(p).empty())
      GTEST_SKIP() << p << " not found: Slurm is not installed (Debian: apt-get install slurm-wlm munge; "
                   << "scripts/deps.sh --test): skipping the test on a real Slurm";
  const fs::path root = fs::temp_directory_path() / ("mrac_slurm_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  LocalSlurm slurm(root / "slurm");
  if (const std::string why = slurm.start(); !why.empty()) GTEST_SKIP() << "Slurm did not start here: " << why;

  // 1. The four Bandai clips (the corpus's shortest), 4 tasks, at 100 Hz; then the merge job.
  const std::string bandai = corpus + "/mocap/bandai";
  const fs::path out = root / "out", local = root / "local";
  int rc = 0;
  std::string log =
      runMrac("batch " + bandai + " -o " + out.string() + " --rate 100 --slurm --array-size 4 --submit", &rc);
  ASSERT_EQ(rc, 0) << log;
  const auto [array, merge] = submittedJobs(log);
  ASSERT_FALSE(merge.empty()) << log;
  ASSERT_TRUE(LocalSlurm::waitJobs(array + "," + merge, 120)) << "the jobs did not end in 120 s";
  EXPECT_EQ(LocalSlurm::jobState(merge), "COMPLETED 0:0") << fileText(out / "slurm" / ("merge-" + merge + ".log"));
  log = runMrac("batch " + bandai + " -o " + local.string() + " --rate 100", &rc);
  ASSERT_EQ(rc, 0) << log;
  expectSameSummary(out, local);
  EXPECT_EQ(mrac::test::csvWithoutSeconds(out / "summary.csv").size(), 5u);

  // 2. 24 clips (the four, six times over, by links): a task cancelled once one of its clips is done, the
  // merge (afterany) naming it; another requeued mid-run, resuming; the first resubmitted alone, merged again.
  const fs::path lib = root / "lib", out2 = root / "out2", local2 = root / "local2";
  for (int c = 1; c <= 6; ++c) {
    fs::create_directories(lib / ("copy" + std::to_string(c)));
    for (const auto& e : fs::directory_iterator(bandai))
      if (e.path().extension() == ".bvh")
        fs::create_symlink(e.path(), lib / ("copy" + std::to_string(c)) / e.path().filename());
  }
  log = runMrac("batch " + lib.string() + " -o " + out2.string() + " --slurm --array-size 4 --submit", &rc);
  ASSERT_EQ(rc, 0) << log;
  const auto jobs2 = submittedJobs(log);
  const std::string array2 = jobs2.first, merge2 = jobs2.second;
  ASSERT_FALSE(merge2.empty()) << log;
  // A task's log: "[i/n] clip: verdict" per clip done. The first task seen mid-run (n >= 4, 1 <= i <= n - 2)
  // is cancelled (scancel); the next, another, requeued (scontrol requeue: what preemption does with
  // PreemptMode=REQUEUE), made eligible at once (Slurm holds a requeued job for 2 minutes).
  int cancelled = 0, requeued = 0;
  const std::regex progress("\\[([0-9]+)/([0-9]+)\\] ");
  waitFor(
      [&] {
        for (int k = 1; k <= 4 && !requeued; ++k) {
          if (k == cancelled) continue;
          const std::string t = fileText(out2 / "slurm" / ("batch-" + array2 + "_" + std::to_string(k) + ".log"));
          int done = 0, total = 0;
          for (auto it = std::sregex_iterator(t.begin(), t.end(), progress); it != std::sregex_iterator(); ++it)
            done = std::stoi((*it)[1]), total = std::stoi((*it)[2]);
          if (total < 4 || done < 1 || done > total - 2) continue;
          const std::string id = array2 + "_" + std::to_string(k);
          if (!cancelled && shell("scancel " + id) == 0) {
            cancelled = k;
          } else if (cancelled && shell("scontrol requeue " + id) == 0) {
            requeued = k;
            shell("scontrol update JobId=" + id + " StartTime=now");
          }
        }
        return requeued > 0 || LocalSlurm::waitJobs(array2, 0);
      },
      120, 20);
  ASSERT_GT(cancelled, 0) << "no task was caught mid-run";
  ASSERT_GT(requeued, 0) << "no second task was caught mid-run";
  const std::string requeued_id = array2 + "_" + std::to_string(requeued);
  EXPECT_TRUE(waitFor(
      [&] {
        std::string reason;
        if (shell("squeue -h -o %r -j " + requeued_id, &reason) == 0 && reason.find("BeginTime") != std::string::npos)
          shell("scontrol update JobId=" + requeued_id + " StartTime=now");  // once it is pending again
        const std::string t = fileText(out2 / "slurm" / ("batch-" + requeued_id + ".log"));
        const size_t again = t.find("DUE TO JOB REQUEUE");
        return again != std::string::npos && t.find("mrac batch (shard", again) != std::string::npos;
      },
      120, 250))
      << "the requeued task did not run again";
  const std::string task = array2 + "_" + std::to_string(cancelled), shard = std::to_string(cancelled) + "/4";
  ASSERT_TRUE(LocalSlurm::waitJobs(array2 + "," + merge2, 120));
  EXPECT_EQ(LocalSlurm::jobState(task).rfind("CANCELLED", 0), 0u) << LocalSlurm::jobState(task);
  // The requeued task ran again into its log (appended) and resumed: its finished clips up to date.
  const std::string requeued_log =
      fileText(out2 / "slurm" / ("batch-" + array2 + "_" + std::to_string(requeued) + ".log"));
  EXPECT_NE(requeued_log.find("DUE TO JOB REQUEUE"), std::string::npos) << requeued_log;
  EXPECT_NE(requeued_log.find("up to date) ("), std::string::npos) << requeued_log;
  EXPECT_NE(requeued_log.find("mrac batch (shard " + std::to_string(requeued) + "/4)"), std::string::npos)
      << requeued_log;
  EXPECT_TRUE(fs::exists(out2 / ("summary.shard-" + std::to_string(requeued) + "-of-4.json")));
  const std::string merge_log = fileText(out2 / "slurm" / ("merge-" + merge2 + ".log"));
  EXPECT_EQ(LocalSlurm::jobState(merge2), "FAILED 8:0") << merge_log;
  EXPECT_NE(merge_log.find("shard " + shard + ": missing"), std::string::npos) << merge_log;
  EXPECT_FALSE(fs::exists(out2 / "summary.csv")) << "nothing merged with a shard missing";
  const std::string killed_log = fileText(out2 / "slurm" / ("batch-" + task + ".log"));
  std::set<std::string> done_before;  // the clips the cancelled task finished
  const std::regex finished("\\] ([^:\\n]+): feasible");
  for (auto it = std::sregex_iterator(killed_log.begin(), killed_log.end(), finished); it != std::sregex_iterator();
       ++it)
    done_before.insert((*it)[1]);
  ASSERT_FALSE(done_before.empty()) << killed_log;
  std::map<std::string, fs::file_time_type> mtimes;
  for (const auto& n : done_before) mtimes[n] = fs::last_write_time(out2 / (n + ".report.json"));

  // Resubmitted (as docs/cluster.md says), then the merge after it.
  std::string sub;
  ASSERT_EQ(shell("sbatch --parsable --array=" + std::to_string(cancelled) + " " +
                      (out2 / "slurm" / "mrac-batch.sbatch").string(),
                  &sub),
            0)
      << sub;
  const std::string again = sub.substr(0, sub.find_first_of(";\n"));
  ASSERT_EQ(
      shell("sbatch --parsable --dependency=afterany:" + again + " " + (out2 / "slurm" / "mrac-merge.sbatch").string(),
            &sub),
      0)
      << sub;
  const std::string merge3 = sub.substr(0, sub.find_first_of(";\n"));
  ASSERT_TRUE(LocalSlurm::waitJobs(again + "," + merge3, 120));
  EXPECT_EQ(LocalSlurm::jobState(merge3), "COMPLETED 0:0") << fileText(out2 / "slurm" / ("merge-" + merge3 + ".log"));
  const std::string resumed = fileText(out2 / "slurm" / ("batch-" + again + "_" + std::to_string(cancelled) + ".log"));
  std::smatch up;  // the clips done before the cancel (at least those it logged) skipped as up to date
  ASSERT_TRUE(std::regex_search(resumed, up, std::regex("\\(([0-9]+) up to date"))) << resumed;
  EXPECT_GE(std::stoul(up[1]), done_before.size()) << resumed;
  for (const auto& [n, t] : mtimes)
    EXPECT_EQ(fs::last_write_time(out2 / (n + ".report.json")), t) << n << " was redone";
  for (const auto& e : fs::directory_iterator(out2))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << "left behind: " << e.path();
  // Nothing lost or duplicated: 24 rows, 24 names, the local batch's summary.
  log = runMrac("batch " + lib.string() + " -o " + local2.string() + " --jobs 2", &rc);
  ASSERT_EQ(rc, 0) << log;
  expectSameSummary(out2, local2, true);
  const auto rows = mrac::test::csvWithoutSeconds(out2 / "summary.csv");
  std::set<std::string> names;
  for (size_t i = 1; i < rows.size(); ++i) names.insert(rows[i][0]);
  EXPECT_EQ(rows.size(), 25u);
  EXPECT_EQ(names.size(), 24u);
  slurm.stop();
  if (!HasFailure()) fs::remove_all(root);
}
