// `slurry sweep SWEEP.toml [--out DIR] [--jobs J] [--threads T] [--dry-run] [--analyze] [--plot]`:
// many runs from one base case and lists of values (README "Sweeps"), resumable.
#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "slurry/analysis/fit_runs.hpp"
#include "slurry/app/commands.hpp"
#include "slurry/campaign/sweep.hpp"
#include "slurry/campaign/sweep_runner.hpp"
#include "slurry/core/cpu_budget.hpp"
#include "slurry/core/error.hpp"
#include "slurry/io/atomic_file.hpp"

namespace slurry {
namespace fs = std::filesystem;
namespace {

// How this executable's `run` sub-command continues from a checkpoint (it is the same binary
// the sweep spawns, so its own option table says).
RestartStyle restart_style(CLI::App& root) {
  CLI::App* run = nullptr;
  try {
    run = root.get_subcommand("run");
  } catch (const CLI::OptionNotFound&) {
    return RestartStyle::None;
  }
  const CLI::Option* opt = run ? run->get_option_no_throw("--restart") : nullptr;
  if (!opt) return RestartStyle::None;
  return opt->get_expected_min() == 0 ? RestartStyle::Flag : RestartStyle::Folder;
}

fs::path self_executable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("/proc/self/exe") : p;
}

// tools/plot_flow_curves.py: beside the current folder, or above the executable (build/X/slurry).
std::optional<fs::path> find_plot_tool() {
  std::error_code ec;
  std::vector<fs::path> candidates = {fs::current_path(ec) / "tools"};
  for (fs::path d = self_executable().parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path())
    candidates.push_back(d / "tools");
  for (const auto& c : candidates)
    if (fs::is_regular_file(c / "plot_flow_curves.py", ec)) return c / "plot_flow_curves.py";
  return std::nullopt;
}

// Fits over the finished runs (as `slurry analyze DIR/runs`) into DIR/analysis.json; with
// `plot`, the flow curves from it as DIR/flow_curves_*.{png,svg}. False if either failed.
bool analyze_and_plot(const fs::path& out, const std::vector<fs::path>& dirs, bool plot) {
  try {
    std::vector<RunRecord> records;
    for (const auto& d : dirs) records.push_back(read_run(d));
    const nlohmann::json report = analyze_runs(records, AnalyzeOptions{});
    write_file_atomically(out / "analysis.json", report.dump(2) + "\n");
    std::cout << format_analysis_table(report);
    std::cout << "analysis in " << (out / "analysis.json").string() << " (`slurry analyze " << (out / "runs").string()
              << "` redoes it with other options)\n";
  } catch (const std::exception& e) {
    std::cerr << "slurry sweep: the analysis failed: " << e.what() << "\n";
    return false;
  }
  if (!plot) return true;
  const auto tool = find_plot_tool();
  if (!tool) {
    std::cerr << "slurry sweep: --plot: tools/plot_flow_curves.py not found (run from the source folder)\n";
    return false;
  }
  std::error_code ec;
  const std::string python = fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
  std::cout.flush();
  const int rc = spawn_and_wait({python, tool->string(), (out / "analysis.json").string(), "--out",
                                 (out / "flow_curves").string()});
  if (rc != 0) {
    std::cerr << fmt::format("slurry sweep: --plot: {} {} failed (exit status {})\n", python, tool->string(), rc);
    return false;
  }
  std::cout << "plots in " << (out / "flow_curves").string() << "_*.png/.svg\n";
  return true;
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  struct Opts {
    std::string file, out;
    int jobs = 0, threads = 1;
    bool dry_run = false, force = false, analyze = false, plot = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "sweep", "many runs from a base case and lists of values (product or zipped), resumable; then fits and plots");
  cmd->add_option("sweep", o->file, "sweep file (TOML): base case + [sweep] lists")->required();
  cmd->add_option("--out", o->out, "output folder (default: the sweep file's output, else out/<sweep file name>)");
  cmd->add_option("--jobs", o->jobs, "runs at once (default: cores / threads per run)")->check(CLI::Range(1, 4096));
  cmd->add_option("--threads", o->threads, "OpenMP threads per run (default 1)")->check(CLI::Range(1, 4096));
  cmd->add_flag("--dry-run", o->dry_run, "list the runs (name, status, overrides) and run nothing");
  cmd->add_flag("--force", o->force, "run time steps above the critical one anyway (passed to each run)");
  cmd->add_flag("--analyze", o->analyze, "fit the finished runs afterwards (as slurry analyze DIR/runs): DIR/analysis.json");
  cmd->add_flag("--plot", o->plot, "--analyze, then tools/plot_flow_curves.py: DIR/flow_curves_*.png/.svg");
  CLI::App* root = &app;
  cmd->callback([o, root] {
    const SweepSpec spec = parse_sweep_file(o->file);
    std::vector<SweepRun> runs = expand_sweep(spec, o->force);
    const fs::path out = o->out.empty() ? fs::path(spec.output) : fs::path(o->out);

    std::vector<RunState> states;
    std::string changed;
    for (auto& r : runs) {
      r.c.run.output = (out / "runs" / r.name).string();
      std::string diff;
      states.push_back(run_state(r.c.run.output, r.c, &diff));
      if (states.back() == RunState::Changed && changed.empty())
        changed = fmt::format("{} holds a run of a different case ({})", r.c.run.output, diff);
    }

    const int cores = usable_cpus();  // its affinity mask and CPU quota (core/cpu_budget.hpp)
    if (o->threads > cores)
      throw InputError("--threads", std::to_string(o->threads), fmt::format("at most the {} cores available", cores));
    const int most = std::max(1, cores / o->threads);
    const int jobs = o->jobs > 0 ? std::min(o->jobs, most) : most;
    if (o->jobs > most)
      std::cerr << fmt::format("slurry sweep: --jobs {} x --threads {} is more than the {} cores: {} at a time\n",
                               o->jobs, o->threads, cores, jobs);
    std::string shape;
    for (const auto& a : spec.axes)
      shape += fmt::format("{}{} ({})", shape.empty() ? "" : spec.zip ? " with " : " x ", a.key, a.values.size());

    if (o->dry_run) {
      std::size_t width = 4;
      for (const auto& r : runs) width = std::max(width, r.name.size());
      std::cout << fmt::format("sweep {}: {} runs, {} -> {}\n", o->file, runs.size(), shape, out.string());
      std::cout << fmt::format("  {:<{}}  {:<8} {}\n", "name", width, "status", "overrides");
      int counts[5] = {0, 0, 0, 0, 0};
      for (std::size_t i = 0; i < runs.size(); ++i) {
        std::string ov;
        for (const auto& s : runs[i].overrides) ov += (ov.empty() ? "" : " ") + s;
        std::cout << fmt::format("  {:<{}}  {:<8} {}\n", runs[i].name, width, to_string(states[i]), ov);
        ++counts[static_cast<int>(states[i])];
      }
      std::cout << fmt::format("{} new, {} partial, {} to extend, {} done; would run {} at a time with {} thread(s) each\n",
                               counts[0], counts[1], counts[4], counts[2], jobs, o->threads);
      if (!changed.empty())
        throw InputError(out.string(), "an earlier sweep's folder",
                         changed + ": remove that run folder, or sweep into another --out");
      return;
    }
    if (!changed.empty())
      throw InputError(out.string(), "an earlier sweep's folder",
                       changed + ": remove that run folder, or sweep into another --out");

    std::cout << fmt::format("sweep {}: {} runs, {} -> {}\n", o->file, runs.size(), shape, out.string());
    SweepRunnerOptions ro;
    ro.out = out;
    ro.exe = self_executable();
    ro.jobs = jobs;
    ro.threads = o->threads;
    ro.force = o->force;
    ro.restart = restart_style(*root);
    const SweepOutcome res = run_sweep(spec, runs, states, ro, std::cout);

    std::cout << fmt::format("sweep: {} runs: {} done ({} this time, {} skipped as done before), {} failed{}; {}\n",
                             res.total, res.done + res.skipped, res.done, res.skipped, res.failed,
                             res.interrupted ? fmt::format(", {} interrupted", res.interrupted) : "",
                             (out / "sweep.csv").string());
    if (res.signal != 0) {
      std::cout << "stopped by a signal; the same command resumes\n";
      std::cout.flush();
      std::exit(128 + res.signal);
    }
    bool analysis_ok = true;
    if ((o->analyze || o->plot) && !res.done_dirs.empty()) analysis_ok = analyze_and_plot(out, res.done_dirs, o->plot);
    if (res.failed > 0) {
      std::string names;
      for (const auto& n : res.failed_names) names += (names.empty() ? "" : ", ") + n;
      throw RuntimeFailure(fmt::format("{} of {} runs failed: {} (see {}/runs/<name>/sweep.log); a rerun retries them",
                                       res.failed, res.total, names, out.string()));
    }
    if (!analysis_ok) throw std::runtime_error("the sweep's runs are done, but its analysis or plot failed");
  });
}

}  // namespace slurry
