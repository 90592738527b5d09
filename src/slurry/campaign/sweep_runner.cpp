#include "slurry/campaign/sweep_runner.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <thread>

#include "slurry/io/atomic_file.hpp"

extern char** environ;

namespace slurry {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

volatile sig_atomic_t g_signal = 0;
volatile sig_atomic_t g_signal_count = 0;

extern "C" void on_stop_signal(int sig) {
  g_signal = sig;
  g_signal_count = g_signal_count + 1;
}

// Catches SIGINT/SIGTERM while the sweep runs (so that the runs can be told and waited for),
// and restores what was there before.
class StopSignals {
 public:
  StopSignals() {
    g_signal = 0;
    g_signal_count = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return buf;
}

void append(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::app);
  out << text;
}

std::string tail_lines(const fs::path& file, std::size_t n) {
  std::ifstream in(file);
  std::deque<std::string> lines;
  std::string l;
  while (std::getline(in, l)) {
    lines.push_back(l);
    if (lines.size() > n) lines.pop_front();
  }
  std::string out;
  for (const auto& s : lines) out += s + "\n";
  return out;
}

nlohmann::json read_summary(const fs::path& run_dir) {
  std::ifstream in(run_dir / "summary.json");
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

std::string command_line(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

// posix_spawn with stdin from /dev/null, stdout/stderr to files (when given), the child in its own
// process group (a terminal's Ctrl-C reaches the sweep, which forwards it once) and default
// signal dispositions.
pid_t spawn(const std::vector<std::string>& argv, const fs::path& stdout_file, const fs::path& stderr_file,
            bool own_group, int* error) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (!stdout_file.empty()) {
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  short flags = POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF;
  if (own_group) {
    flags = static_cast<short>(flags | POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
  }
  posix_spawnattr_setflags(&attr, flags);

  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const bool search = argv[0].find('/') == std::string::npos;
  const int rc = search ? posix_spawnp(&pid, argv[0].c_str(), &fa, &attr, args.data(), environ)
                        : posix_spawn(&pid, argv[0].c_str(), &fa, &attr, args.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  *error = rc;
  return rc == 0 ? pid : -1;
}

int exit_status(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : 1; }

}  // namespace

int spawn_and_wait(const std::vector<std::string>& argv) {
  int err = 0;
  const pid_t pid = spawn(argv, {}, {}, false, &err);
  if (pid < 0) return 127;
  int st = 0;
  while (waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) return 1;
  return exit_status(st);
}

SweepOutcome run_sweep(const SweepSpec& spec, const std::vector<SweepRun>& runs, const std::vector<RunState>& states,
                       const SweepRunnerOptions& o, std::ostream& log) {
  SweepOutcome out;
  out.total = static_cast<int>(runs.size());
  std::vector<SweepRow> rows(runs.size());
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    rows[i].run = &runs[i];
    const fs::path dir = runs[i].c.run.output;
    if (states[i] == RunState::Done) {
      rows[i].summary = read_summary(dir);
      if (!rows[i].summary.is_null()) {
        rows[i].status = "done";
        rows[i].exit_code = 0;
        ++out.skipped;
        out.done_dirs.push_back(dir);
        log << fmt::format("{}: done before, skipped\n", runs[i].name);
        continue;
      }
    }
    rows[i].status = states[i] == RunState::Partial ? "partial" : states[i] == RunState::Extend ? "extend" : "pending";
    queue.push_back(i);
  }
  fs::create_directories(o.out / "runs");
  const fs::path csv = o.out / "sweep.csv";
  auto write_csv = [&] { write_file_atomically(csv, sweep_csv(spec.axes, rows)); };
  write_csv();
  if (queue.empty()) return out;
  log << fmt::format("{} run(s) to do, {} at a time, {} thread(s) each; results in {}\n", queue.size(), o.jobs,
                     o.threads, csv.string());
  log.flush();

  struct Running {
    std::size_t index;
    Clock::time_point start;
  };
  std::map<pid_t, Running> running;
  const StopSignals signals;
  int forwarded = 0;
  int finished = 0;
  const int to_do = static_cast<int>(queue.size());

  auto launch = [&](std::size_t i) {
    const SweepRun& r = runs[i];
    const fs::path dir = r.c.run.output;
    fs::create_directories(dir);
    // An extension: the shorter run's summary.json is kept under its strain's name, so that the
    // folder (case.toml of the longer run, its checkpoint) reads as partial, not done, until the
    // longer run writes its own summary: a failed or interrupted extension is retried.
    if (states[i] == RunState::Extend && fs::is_regular_file(dir / "summary.json")) {
      const nlohmann::json old = read_summary(dir);
      const std::string name = old.is_object() && old.contains("strain") && old["strain"].is_number()
                                   ? fmt::format("summary_strain_{:.3g}.json", old["strain"].get<double>())
                                   : std::string("summary_before_extension.json");
      std::error_code ec;
      fs::rename(dir / "summary.json", dir / name, ec);
      if (ec) fs::remove(dir / "summary.json", ec);
      append(dir / "sweep.log", fmt::format("{} extend: the shorter run's summary.json is now {}\n", now_text(), name));
    }
    const fs::path case_file = dir / "case.toml";
    write_file_atomically(case_file, to_toml(r.c));
    std::vector<std::string> argv = {o.exe.string(), "run", case_file.string(), "--out", dir.string(),
                                     "--threads", std::to_string(o.threads), "--quiet"};
    if (o.force) argv.push_back("--force");
    const bool resume =
        (states[i] == RunState::Partial || states[i] == RunState::Extend) && find_checkpoint(dir).has_value();
    if (resume && o.restart == RestartStyle::Flag) argv.push_back("--restart");
    if (resume && o.restart == RestartStyle::Folder) argv.insert(argv.end(), {"--restart", dir.string()});
    const std::string cmd = command_line(argv);
    std::string note;
    if (resume && o.restart == RestartStyle::None) note = " (it has a checkpoint, but this slurry run has no --restart: from the start)";
    append(dir / "sweep.log", fmt::format("{} start: {}{}\n", now_text(), cmd, note));
    int err = 0;
    const pid_t pid = spawn(argv, dir / "stdout.log", dir / "stderr.log", true, &err);
    if (pid < 0) {
      rows[i].status = "failed";
      rows[i].exit_code = 127;
      append(dir / "sweep.log", fmt::format("{} failed: could not start ({})\n", now_text(), std::strerror(err)));
      log << fmt::format("{}: could not start {}: {}\n", r.name, o.exe.string(), std::strerror(err));
      ++out.failed;
      ++finished;
      out.failed_names.push_back(r.name);
      return;
    }
    rows[i].status = "running";
    running[pid] = {i, Clock::now()};
    log << fmt::format("{}: started{}{}\n", r.name, resume && o.restart != RestartStyle::None ? " (resuming)" : "",
                       note);
    log.flush();
  };

  auto finish = [&](pid_t pid, int st) {
    const auto it = running.find(pid);
    if (it == running.end()) return;
    const std::size_t i = it->second.index;
    const double seconds = std::chrono::duration<double>(Clock::now() - it->second.start).count();
    running.erase(it);
    ++finished;
    const SweepRun& r = runs[i];
    const fs::path dir = r.c.run.output;
    const int code = exit_status(st);
    nlohmann::json summary = code == 0 ? read_summary(dir) : nlohmann::json(nullptr);
    if (code == 0 && !summary.is_null()) {
      rows[i].status = "done";
      rows[i].exit_code = 0;
      rows[i].summary = summary;
      ++out.done;
      out.done_dirs.push_back(dir);
      append(dir / "sweep.log", fmt::format("{} done in {:.1f} s\n", now_text(), seconds));
      const auto err = summary.value("eta_r_err", nlohmann::json(nullptr));
      log << fmt::format("[{}/{}] {}: done in {:.1f} s, eta_r = {:.4g}{}\n", finished, to_do, r.name, seconds,
                         summary.value("eta_r", 0.0), err.is_number() ? fmt::format(" +- {:.2g}", err.get<double>()) : "");
    } else {
      const bool interrupted = g_signal != 0;
      rows[i].status = interrupted ? "interrupted" : "failed";
      rows[i].exit_code = code;
      const std::string tail = tail_lines(dir / "stderr.log", 20);
      append(dir / "sweep.log",
             fmt::format("{} {}: exit status {} after {:.1f} s{}\n{}", now_text(), rows[i].status, code, seconds,
                         code == 0 ? " but no summary.json" : "",
                         tail.empty() ? "" : "--- stderr (last lines) ---\n" + tail + "---\n"));
      if (interrupted) {
        ++out.interrupted;
        log << fmt::format("[{}/{}] {}: interrupted (exit status {})\n", finished, to_do, r.name, code);
      } else {
        ++out.failed;
        out.failed_names.push_back(r.name);
        const auto last = tail.rfind('\n', tail.size() >= 2 ? tail.size() - 2 : 0);
        const std::string last_line = tail.empty() ? "" : tail.substr(last == std::string::npos ? 0 : last + 1);
        log << fmt::format("[{}/{}] {}: FAILED, exit status {}: {}", finished, to_do, r.name, code,
                           last_line.empty() ? "(no message)\n" : last_line);
      }
    }
    log.flush();
    write_csv();
  };

  while ((!queue.empty() && g_signal == 0) || !running.empty()) {
    bool launched = false;
    while (g_signal == 0 && static_cast<int>(running.size()) < o.jobs && !queue.empty()) {
      const std::size_t i = queue.front();
      queue.pop_front();
      launch(i);
      launched = true;
    }
    if (launched) write_csv();
    if (g_signal != 0 && forwarded < g_signal_count) {
      if (forwarded == 0)
        log << fmt::format("{}: passing it to {} run(s) and waiting for them (a rerun of the same command resumes)\n",
                           g_signal == SIGINT ? "SIGINT" : "SIGTERM", running.size());
      for (const auto& [pid, r] : running) kill(pid, g_signal);
      forwarded = g_signal_count;
      log.flush();
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, WNOHANG);
    if (pid > 0) {
      finish(pid, st);
    } else if (pid < 0 && errno == ECHILD) {
      break;  // nothing left to wait for
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  out.signal = g_signal;
  write_csv();
  out.done_dirs.clear();  // in the sweep's order, for the analysis
  for (const auto& r : rows)
    if (r.status == "done") out.done_dirs.emplace_back(r.run->c.run.output);
  return out;
}

}  // namespace slurry
