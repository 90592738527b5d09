// DEM and shear-cell validation cases of `slurry validate`: each compares a measured number
// with an analytical one and writes its data beside result.json.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "slurry/app/validation.hpp"
#include "slurry/interactions/contact_parameters.hpp"
#include "slurry/io/atomic_file.hpp"
#include "slurry/sim/run.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {
namespace {

namespace fs = std::filesystem;

ValidationResult finish(const fs::path& dir, ValidationResult r) {
  fs::create_directories(dir);
  write_result_json(dir, r);
  return r;
}

// Head-on collision of two free 5 um spheres, no fluid: the restitution coefficient and the
// contact duration pi/omega of the damped oscillator with the pair's m* and k_n (Eqs. 32-33).
std::vector<ValidationResult> collision(const fs::path& out) {
  std::vector<ValidationResult> results;
  for (double e : {0.5, 0.9}) {
    Case c;
    c.fluid.model = "none";
    c.domain.size = {60e-6, 60e-6, 60e-6};
    c.domain.shear_rate = 1.0;
    c.particles.radii = {5e-6};
    c.particles.volume_shares = {1.0};
    c.particles.asperities = {2.5e-9};
    c.particles.restitution = e;
    c.particles.time_step = 1e-11;
    c.fluid.time_step = 1e-11;
    const double a = 5e-6, v0 = 0.01, gap0 = 5e-9 + 1e-9;
    Packing pk;
    pk.position = {{30e-6 - a - gap0 / 2, 30e-6, 30e-6}, {30e-6 + a + gap0 / 2, 30e-6, 30e-6}};
    pk.radius = {a, a};
    pk.species = {0, 0};
    Simulation sim(c, pk);
    auto& p = sim.particles();
    for (std::size_t i = 0; i < 2; ++i) p.vx[i] = p.id[i] == 0 ? v0 : -v0;
    sim.compute_forces(nullptr, nullptr);
    std::string trace = "time,gap,relative_velocity\n";
    double t_start = -1, t_end = -1;
    for (int s = 0; s < 100000 && t_end < 0; ++s) {
      sim.step();
      const std::size_t i0 = p.id[0] == 0 ? 0 : 1, i1 = 1 - i0;
      const double h = p.x[i1] - p.x[i0] - 2 * a;
      if (s % 20 == 0) trace += fmt::format("{:.6e},{:.6e},{:.6e}\n", sim.time(), h, p.vx[i1] - p.vx[i0]);
      const bool touching = h < 5e-9;
      if (touching && t_start < 0) t_start = sim.time();
      if (!touching && t_start >= 0) t_end = sim.time();
    }
    const std::size_t i0 = p.id[0] == 0 ? 0 : 1, i1 = 1 - i0;
    const double e_meas = (p.vx[i1] - p.vx[i0]) / (2 * v0);
    const auto& k = sim.model().pair[0][0];
    const double duration = std::numbers::pi / contact_frequency(k.m_eff, k.k_n, k.gamma_n);
    const fs::path dir = out / fmt::format("e{}", e);
    fs::create_directories(dir);
    write_file_atomically(dir / "trace.csv", trace);
    results.push_back(finish(dir, {fmt::format("collision/e{}", e), std::abs(e_meas - e) <= 0.01 * e,
                                   "restitution coefficient (|value - expected| <= tolerance)", e_meas, e, 0.01 * e,
                                   fmt::format("contact duration {:.5g} s vs pi/omega = {:.5g} s ({:+.2f}%)",
                                               t_end - t_start, duration, 100 * (t_end - t_start - duration) / duration)}));
    const double rel = (t_end - t_start - duration) / duration;
    results.push_back(finish(dir / "duration", {fmt::format("collision/e{}/duration", e), std::abs(rel) <= 0.02,
                                                "contact duration / (pi/omega) - 1", rel, 0.0, 0.02, ""}));
  }
  return results;
}

RunResult shear_run(const fs::path& dir, const std::vector<std::string>& sets) {
  const Case c = apply_overrides(default_case(), sets);
  RunOptions o;
  o.out = dir;
  o.progress = false;
  return run_case(c, o);
}

std::vector<std::pair<double, double>> read_profile(const fs::path& f, const std::string& column) {
  std::ifstream in(f);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) head.push_back(h);
  std::size_t col = 0;
  while (col < head.size() && head[col] != column) ++col;
  std::vector<std::pair<double, double>> out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<double> v;
    for (std::string x; std::getline(ls, x, ',');) v.push_back(std::stod(x));
    out.push_back({v[0], v[col]});
  }
  return out;
}

// Lees-Edwards at phi = 0.45 (mu = 1, prescribed flow): the time-averaged solid x-velocity is
// linear in z with slope gamma-dot (least squares over the z-bins).
std::vector<ValidationResult> lees_edwards(const fs::path& out) {
  const double gd = 3000;
  shear_run(out, {"domain.boundary=lees-edwards", "fluid.model=prescribed", "particles.volume_fraction=0.45", "lubrication.enabled=false",
                  "domain.size=[\"80 um\", \"80 um\", \"100 um\"]", "domain.cells=[1, 1, 10]", "run.strain=6",
                  "run.average_from=1", "domain.shear_rate=3000"});
  const auto prof = read_profile(out / "profiles.csv", "u_x_solid");
  double mz = 0, mu = 0;
  for (auto [z, u] : prof) { mz += z; mu += u; }
  mz /= static_cast<double>(prof.size());
  mu /= static_cast<double>(prof.size());
  double sxy = 0, sxx = 0;
  for (auto [z, u] : prof) { sxy += (z - mz) * (u - mu); sxx += (z - mz) * (z - mz); }
  const double slope = sxy / sxx / gd;
  fs::copy_file(out / "profiles.csv", out / "profile.csv", fs::copy_options::overwrite_existing);
  return {finish(out, {"lees_edwards/profile", std::abs(slope - 1) <= 0.02,
                       "least-squares slope of the mean solid u_x(z) / gamma-dot", slope, 1.0, 0.02,
                       "phi = 0.45, mu = 1, 80 x 80 x 100 um, strains 1-6"})};
}

// Dilute limit with Lees-Edwards, lubrication and the Batchelor-Green fluid part: eta_r close
// to 1 + 2.5 phi + 7.6 phi^2 at phi = 0.05, the pair contributions small.
std::vector<ValidationResult> dilute(const fs::path& out) {
  const double phi = 0.05;
  const RunResult r = shear_run(out, {"domain.boundary=lees-edwards", "fluid.model=prescribed", "particles.volume_fraction=0.05",
                                      "lubrication.enabled=true", "domain.size=[\"80 um\", \"80 um\", \"80 um\"]",
                                      "domain.cells=[1, 1, 8]", "run.strain=4", "run.average_from=1"});
  const double expected = 1 + 2.5 * phi + 7.6 * phi * phi;
  const double rel = (r.eta_r - expected) / expected;
  return {finish(out, {"dilute/phi0.05", std::abs(rel) <= 0.05, "eta_r (Lees-Edwards, lubrication, BG)", r.eta_r,
                       expected, 0.05 * expected,
                       fmt::format("pair contributions: contact {:.3g}, lubrication {:.3g} ({:.2g}% of eta_r)",
                                   r.contact, r.lubrication, 100 * (r.contact + r.lubrication) / r.eta_r)})};
}

}  // namespace

std::vector<ValidationCase> dem_validation_cases() {
  return {
      {"collision", "head-on collision: restitution and contact duration (Eqs. 27, 32-33)", false, collision},
      {"lees_edwards", "Lees-Edwards shear at phi = 0.45: linear mean velocity profile", false, lees_edwards},
      {"dilute", "Lees-Edwards at phi = 0.05: eta_r vs 1 + 2.5 phi + 7.6 phi^2", false, dilute},
  };
}

}  // namespace slurry
