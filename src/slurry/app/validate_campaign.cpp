// Long validation cases (`slurry validate --long`), subsets of the campaigns of issue 6 as
// unattended, resumable commands: the box-size test (OUT/box_height/) and three points of the
// Fig. 5 rate sweep (OUT/rate_sweep/). The runs are ordinary `slurry run` folders, continued from
// their checkpoints if interrupted, reused once finished.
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
nlohmann::json run_or_reuse(const fs::path& dir, const Case& c) {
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

nlohmann::json campaign_run(const fs::path& dir, double Lz_um) {
  const int nz = static_cast<int>(std::lround(Lz_um / 30.0));
  return run_or_reuse(
      dir, apply_overrides(Case{}, {"run.strain=12", "run.average_from=4",
                                    fmt::format("domain.size=[\"60 um\", \"60 um\", \"{:g} um\"]", Lz_um),
                                    fmt::format("domain.cells=[2, 2, {}]", nz), "domain.shear_rate=\"3000 1/s\"",
                                    "particles.volume_fraction=0.55", "particles.friction=1.0", "lubrication.enabled=true",
                                    "fluid.model=resolved", "output.every=0.02", "output.checkpoint_every=1.0"}));
}

// One point of examples/campaign/fig5.toml: phi 0.55, mu 1, repulsive (Debye length 0.05 a =
// 0.2958 um), gamma-dot/gamma-dot* = x through F0, 500 1/s, 60 x 60 x 360 um, resolved, 8 strains.
nlohmann::json rate_sweep_run(const fs::path& dir, double x) {
  return run_or_reuse(
      dir, apply_overrides(Case{}, {"run.strain=8", "run.average_from=3", "domain.size=[\"60 um\", \"60 um\", \"360 um\"]",
                                    "domain.cells=[2, 2, 12]", "domain.shear_rate=\"500 1/s\"",
                                    "particles.volume_fraction=0.55", "particles.friction=1.0", "lubrication.enabled=true",
                                    "fluid.model=resolved", "repulsion.enabled=true", "repulsion.debye_length=\"0.2958 um\"",
                                    fmt::format("repulsion.rate_ratio={:g}", x), "output.every=0.02",
                                    "output.checkpoint_every=1.0"}));
}

double num(const nlohmann::json& j, const char* k) { return j[k].is_number() ? j[k].get<double>() : std::nan(""); }
double contribution(const nlohmann::json& j, const char* k) {
  return j["contributions"][k].is_number() ? j["contributions"][k].get<double>() : std::nan("");
}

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

// Momentum balance of a run: the bulk stress and the top wall's agree within two combined errors.
ValidationResult bulk_vs_wall(const std::string& name, const nlohmann::json& j) {
  ValidationResult r;
  r.name = name;
  r.metric = "|eta_r(bulk) - eta_r(top wall)|, in combined standard errors (upper bound)";
  r.value = std::abs(num(j, "eta_r") - num(j, "eta_r_wall")) / std::hypot(num(j, "eta_r_err"), num(j, "eta_r_wall_err"));
  r.expected = 0;
  r.tolerance = 2;
  r.passed = std::isfinite(r.value) && r.value <= r.tolerance;
  r.detail = fmt::format("bulk {:.4g} +- {:.2g}, top wall {:.4g} +- {:.2g}, bottom wall {:.4g}", num(j, "eta_r"),
                         num(j, "eta_r_err"), num(j, "eta_r_wall"), num(j, "eta_r_wall_err"), num(j, "eta_r_wall_bottom"));
  return r;
}

// The paper's Fig. 5 (Sec. VI.A) in three points, x = 0.03, 1, 10: the repulsive contribution
// dominates below x = 1 and the contact one above it ("the crossover value of x = 1"), and the
// viscosity grows from x = 1 to x = 10 (the shear-thickening, transitional regime).
std::vector<ValidationResult> rate_sweep(const fs::path& out) {
  // (x = 0.03 rather than 0.1: at 0.1 the suspension keeps restructuring for 16 strains, which an
  // 8-strain window cannot average; docs/validation.md, Figs. 5-7, convergence.)
  const nlohmann::json lo = rate_sweep_run(out / "x0.03", 0.03), mid = rate_sweep_run(out / "x1", 1.0),
                       hi = rate_sweep_run(out / "x10", 10.0);
  std::vector<ValidationResult> res;
  // One contribution dominating another at one rate: their ratio below 1.
  const auto dominance = [](const std::string& name, const std::string& metric, const nlohmann::json& j, const char* minor,
                            const char* major) {
    ValidationResult d;
    d.name = name;
    d.metric = metric;
    d.value = contribution(j, minor) / contribution(j, major);
    d.expected = 0;
    d.tolerance = 1;
    d.passed = std::isfinite(d.value) && d.value < d.tolerance;
    d.detail = fmt::format("contact {:.4g}, repulsion {:.4g}, lubrication {:.4g}, fluid {:.4g}; eta_r {:.4g} +- {:.2g}",
                           contribution(j, "contact"), contribution(j, "repulsion"), contribution(j, "lubrication"),
                           contribution(j, "fluid"), num(j, "eta_r"), num(j, "eta_r_err"));
    return d;
  };
  res.push_back(dominance("rate_sweep/repulsion_dominates_at_x0.03",
                          "contact / repulsive contribution at gamma-dot/gamma-dot* = 0.03 (upper bound; paper: repulsion "
                          "dominates)",
                          lo, "contact", "repulsion"));
  res.push_back(dominance("rate_sweep/contact_dominates_at_x10",
                          "repulsive / contact contribution at gamma-dot/gamma-dot* = 10 (upper bound; paper: contact "
                          "dominates)",
                          hi, "repulsion", "contact"));
  ValidationResult r;
  r.name = "rate_sweep/thickening_x1_to_x10";
  r.metric = "(eta_r(x = 10) - eta_r(x = 1)) in combined standard errors (lower bound 2; paper: shear thickening)";
  r.value = (num(hi, "eta_r") - num(mid, "eta_r")) / std::hypot(num(hi, "eta_r_err"), num(mid, "eta_r_err"));
  r.expected = 0;
  r.tolerance = 2;
  r.passed = std::isfinite(r.value) && r.value > r.tolerance;
  r.detail = fmt::format("eta_r(1) = {:.4g} +- {:.2g}, eta_r(10) = {:.4g} +- {:.2g}", num(mid, "eta_r"), num(mid, "eta_r_err"),
                         num(hi, "eta_r"), num(hi, "eta_r_err"));
  res.push_back(r);
  for (const auto& [tag, j] : {std::pair{"x0.03", &lo}, std::pair{"x1", &mid}, std::pair{"x10", &hi}}) {
    res.push_back(bulk_vs_wall(fmt::format("rate_sweep/{}_bulk_vs_wall", tag), *j));
    res.push_back(halves(fmt::format("rate_sweep/{}_window", tag), *j));
  }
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
           true, box_height},
          {"rate_sweep",
           "Fig. 5 at x = 0.03, 1, 10 (phi 0.55, mu 1, Debye 0.05 a, 500 1/s): repulsion/contact crossover, thickening, "
           "bulk = walls, converged windows (resolved; ~40 min)",
           true, rate_sweep}};
}

}  // namespace slurry
