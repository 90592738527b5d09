// `slurry analyze DIR...`: fits on finished runs (DESIGN.md §1; docs/analysis.md).
#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "slurry/analysis/fit_runs.hpp"
#include "slurry/app/commands.hpp"
#include "slurry/core/error.hpp"
#include "slurry/io/atomic_file.hpp"

namespace slurry {

void add_analyze_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> dirs;
    double fix_C = 1.0, fix_lambda = 2.0;
    bool free_C = false, free_lambda = false, json = false;
    std::optional<double> phi_j_frictionless, phi_j_frictional;
    std::vector<double> regimes{0.3, 10.0};
    double alpha = 1.0;
    std::string out;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "analyze",
      "fits on finished runs: Krieger-Dougherty (Eq. 51) per phi sweep; gamma-dot* (Eq. 52), H (Eqs. 55, 62), "
      "phi_j* (Eq. 56), lambda (Eq. 57), k_R (Eq. 66) per repulsive run");
  cmd->add_option("dirs", o->dirs,
                  "run folders (each with summary.json and case.toml); a folder without summary.json stands "
                  "for its sub-folders that have one")
      ->required();
  auto* fc = cmd->add_option("--fix-C", o->fix_C, "value of the fixed C of Eqs. (51), (57) (default 1, the paper's)");
  auto* fl = cmd->add_option("--fix-lambda", o->fix_lambda, "value of the fixed lambda of Eq. (51) (default 2)");
  cmd->add_flag("--free-C", o->free_C, "fit C in Eq. (51) instead of fixing it")->excludes(fc);
  cmd->add_flag("--free-lambda", o->free_lambda, "fit lambda in Eq. (51) instead of fixing it")->excludes(fl);
  cmd->add_option("--phi-j-frictionless", o->phi_j_frictionless,
                  "phi_j of the frictionless regime (default: the fit of a mu = 0 non-repulsive phi sweep among "
                  "DIRs, else 0.66)");
  cmd->add_option("--phi-j-frictional", o->phi_j_frictional,
                  "phi_j of the frictional regime (default: the fit of a non-repulsive phi sweep with the run's "
                  "mu among DIRs, else 0.61)");
  cmd->add_option("--regimes", o->regimes,
                  "gamma-dot/gamma-dot* bounds of the transitional regime: LOW HIGH (default 0.3 10)")
      ->expected(2)
      ->delimiter(',');
  cmd->add_option("--alpha", o->alpha,
                  "alpha of Eq. (62) for H where h_bar is not measured (default 1: Eq. 55 as an equality)");
  cmd->add_flag("--json", o->json, "print the report as JSON (stable names, docs/analysis.md)");
  cmd->add_option("--out", o->out, "also write the JSON report to FILE (atomically)");
  cmd->callback([o] {
    AnalyzeOptions a;
    a.fix_C = o->free_C ? std::nullopt : std::optional(o->fix_C);
    a.fix_lambda = o->free_lambda ? std::nullopt : std::optional(o->fix_lambda);
    a.phi_j_frictionless = o->phi_j_frictionless;
    a.phi_j_frictional = o->phi_j_frictional;
    if (o->regimes.size() != 2)
      throw InputError("--regimes", fmt::format("{} values", o->regimes.size()), "two rate ratios LOW,HIGH");
    a.frictionless_below = o->regimes[0];
    a.frictional_above = o->regimes[1];
    a.alpha = o->alpha;
    if (!(a.alpha > 0)) throw InputError("--alpha", fmt::format("{}", a.alpha), "> 0");
    if (a.fix_C && !(*a.fix_C > 0)) throw InputError("--fix-C", fmt::format("{}", *a.fix_C), "> 0");
    validate(JammingRegimes{a.phi_j_frictionless.value_or(0.66), a.phi_j_frictional.value_or(0.61),
                            a.frictionless_below, a.frictional_above});

    std::vector<RunRecord> runs;
    for (const auto& d : expand_run_dirs(o->dirs)) runs.push_back(read_run(d));
    const nlohmann::json report = analyze_runs(runs, a);
    if (!o->out.empty()) write_file_atomically(o->out, report.dump(2) + "\n");
    if (o->json) std::cout << report.dump(2) << "\n";
    else std::cout << format_analysis_table(report);
  });
}

}  // namespace slurry
