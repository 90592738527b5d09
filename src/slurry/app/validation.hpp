#pragma once
// Built-in validation cases (`slurry validate NAME`): each compares a measured number with an
// analytical or published one and writes its data to OUT/NAME[/VARIANT]/ with result.json
// (name, passed, metric, value, expected, tolerance) so anyone can redo the comparison.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace slurry {

struct ValidationResult {
  std::string name;      // e.g. "couette/phi0.3"
  bool passed = false;
  std::string metric;    // what was compared, e.g. "max |u - u_exact| / U_wall"
  double value = 0;      // measured
  double expected = 0;   // reference
  double tolerance = 0;  // allowed |value - expected| (or bound, see metric)
  std::string detail;    // one line for the table (e.g. the convergence order per grid)
};

struct ValidationCase {
  std::string name;
  std::string description;
  bool long_only = false;  // run only with --long
  // Runs the case, writing into out_dir (already created: OUT/NAME). Returns one result per variant.
  std::function<std::vector<ValidationResult>(const std::filesystem::path& out_dir)> run;
};

// Each group of cases lives in its own file (validate_<group>.cpp) and is listed here.
std::vector<ValidationCase> fluid_validation_cases();
std::vector<ValidationCase> dem_validation_cases();
std::vector<ValidationCase> campaign_validation_cases();  // long ones (--long)

// Writes result.json into dir (atomically) for one result.
void write_result_json(const std::filesystem::path& dir, const ValidationResult& r);

}  // namespace slurry
