// Long validation cases (`slurry validate --long`): the box-size test of the campaigns (issue 6)
// as one unattended, resumable command. The runs are ordinary `slurry run` folders under
// OUT/box_height/, continued from their checkpoints if interrupted, reused once finished.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "slurry/app/validation.hpp"
#include "slurry/core/case.hpp"
#include "slurry/sim/run.hpp"

namespace slurry {
namespace {

namespace fs = std::filesystem;

// The campaign's case (examples/box_size/base.toml, shorter): phi = 0.55, mu = 1, non-repulsive,
// lubrication, resolved fluid on 30 um cells, 3000 1/s, 12 strains averaged over 4-12.
nlohmann::json campaign_run(const fs::path& dir, double Lz_um) {
  const int nz = static_cast<int>(std::lround(Lz_um / 30.0));
  const Case c = apply_overrides(
      Case{}, {"run.strain=12", "run.average_from=4", fmt::format("domain.size=[\"60 um\", \"60 um\", \"{:g} um\"]", Lz_um),
               fmt::format("domain.cells=[2, 2, {}]", nz), "domain.shear_rate=\"3000 1/s\"", "particles.volume_fraction=0.55",
               "particles.friction=1.0", "lubrication.enabled=true", "fluid.model=resolved", "output.every=0.02",
               "output.checkpoint_every=1.0"});
  if (!fs::exists(dir / "summary.json")) {
    RunOptions o;
    o.out = dir;
    o.progress = true;
    o.restart = fs::exists(dir / "checkpoint.h5");
    run_case(c, o);
  }
  std::ifstream in(dir / "summary.json");
  return nlohmann::json::parse(in);
}

double num(const nlohmann::json& j, const char* k) { return j[k].is_number() ? j[k].get<double>() : std::nan(""); }

ValidationResult halves(const std::string& name, const nlohmann::json& j) {
  const double a = num(j, "eta_r_first_half"), b = num(j, "eta_r_second_half");
  const double s = std::hypot(num(j, "eta_r_first_half_err"), num(j, "eta_r_second_half_err"));
  ValidationResult r;
  r.name = name;
  r.metric = "|eta_r(second half) - eta_r(first half)| of the window, in combined standard errors (upper bound)";
  r.value = std::abs(b - a) / s;
  r.expected = 0;
  r.tolerance = 2;
  r.passed = std::isfinite(r.value) && r.value <= r.tolerance;
  r.detail = fmt::format("first half {:.4g} +- {:.2g}, second half {:.4g} +- {:.2g}", a, num(j, "eta_r_first_half_err"),
                         b, num(j, "eta_r_second_half_err"));
  return r;
}

std::vector<ValidationResult> box_height(const fs::path& out) {
  const nlohmann::json a = campaign_run(out / "Lz360", 360), b = campaign_run(out / "Lz720", 720);
  std::vector<ValidationResult> res;
  ValidationResult r;
  r.name = "box_height/Lz360_vs_Lz720";
  r.metric = "eta_r(Lz = 720 um) / eta_r(Lz = 360 um) - 1 (phi 0.55, mu 1, resolved, 60 x 60 um, 12 strains)";
  r.value = num(b, "eta_r") / num(a, "eta_r") - 1;
  r.expected = 0;
  r.tolerance = 0.10;
  r.passed = std::isfinite(r.value) && std::abs(r.value) <= r.tolerance;
  r.detail = fmt::format("Lz 360 um: {:.4g} +- {:.2g} ({} particles); 720 um: {:.4g} +- {:.2g} ({} particles); paper's KD "
                         "(phi_j 0.61, C 1, lambda 2): 103",
                         num(a, "eta_r"), num(a, "eta_r_err"), a["n_particles"].get<long>(), num(b, "eta_r"),
                         num(b, "eta_r_err"), b["n_particles"].get<long>());
  res.push_back(r);
  res.push_back(halves("box_height/Lz360_window", a));
  res.push_back(halves("box_height/Lz720_window", b));
  for (const auto& v : res) {
    const fs::path d = out / v.name.substr(v.name.find('/') + 1);
    fs::create_directories(d);
    write_result_json(d, v);
  }
  return res;
}

}  // namespace

std::vector<ValidationCase> campaign_validation_cases() {
  return {{"box_height",
           "the campaign box: phi 0.55, mu 1 in Lz = 360 vs 720 um within 10%, converged windows (resolved; ~20 min)",
           true, box_height}};
}

}  // namespace slurry
