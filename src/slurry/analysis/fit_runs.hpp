#pragma once
// Finished runs as `slurry analyze` sees them (DIR/summary.json + DIR/case.toml), their grouping
// and the whole analysis: KD fits of phi sweeps (Eq. 51) and the apparent-particle model of
// rate sweeps (Eqs. 52, 55-57, 62, 66). The JSON it returns is the `slurry analyze --json`
// report; its names are stable (docs/analysis.md).
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slurry/analysis/fit_apparent_particles.hpp"

namespace slurry {

struct RunRecord {
  std::filesystem::path dir;
  std::string name;
  // summary.json
  double phi = 0, eta_r = 0, eta_r_err = 0, shear_rate = 0;
  std::optional<double> eta_r_wall, rate_ratio, h_bar;
  std::map<std::string, double> contributions, contributions_err;
  // case.toml
  double friction = 0, viscosity = 0, phi_case = 0;
  std::vector<double> radii, asperities;
  bool repulsion = false, lubrication = false;
  double debye_length = 0;
  std::optional<double> F0, case_rate_ratio;
  std::string fluid_model, boundary;

  double a() const;      // sqrt(a1 a2), or a1 (the paper's scalar radius)
  double delta() const;  // sqrt(delta_11 delta_22), delta_rr = 2 x asperity half-width r
};

// Reads DIR/summary.json and DIR/case.toml. InputError naming the file (and the field) when one
// is missing, is not valid JSON/TOML, or lacks a needed value.
RunRecord read_run(const std::filesystem::path& dir);

// The run folders of the arguments: a folder with summary.json is a run; a folder without one
// stands for its immediate sub-folders that have one (e.g. a sweep's output folder).
std::vector<std::filesystem::path> expand_run_dirs(const std::vector<std::string>& args);

struct AnalyzeOptions {
  std::optional<double> fix_C = 1.0, fix_lambda = 2.0;  // nullopt: free (Eq. 51 fits)
  // phi_j of the apparent particles in the frictionless and frictional regimes; nullopt: the
  // fitted phi_j of the matching non-repulsive phi sweep in this analysis, else 0.66 / 0.61.
  std::optional<double> phi_j_frictionless, phi_j_frictional;
  double frictionless_below = 0.3, frictional_above = 10.0;
  double alpha = 1.0;  // Eq. (62) factor used for H when h_bar is not measured (1: Eq. 55)
};

nlohmann::json analyze_runs(const std::vector<RunRecord>& runs, const AnalyzeOptions& options);

// The human-readable tables of an analyze report.
std::string format_analysis_table(const nlohmann::json& report);

}  // namespace slurry
