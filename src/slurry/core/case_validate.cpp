// Range and combination checks of a Case, and the built-in default case.
#include <fmt/format.h>

#include <cmath>
#include <numeric>

#include "slurry/core/case.hpp"
#include "slurry/core/error.hpp"

namespace slurry {
namespace {

std::string g(double v) { return fmt::format("{:g}", v); }

void require(bool ok, const std::string& key, const std::string& value, const std::string& allowed) {
  if (!ok) throw InputError(key, value, allowed);
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

Case default_case() {
  // Small enough to finish in about a minute on 2 cores: Table I particles and fluid (with
  // lubrication) in a box of 60 x 60 x 150 um (about 25 mean radii tall) at phi = 0.45, sheared
  // six times faster than Table I so that it reaches a steady state in that minute
  // (rho gamma-dot a^2/eta = 0.1, still small).
  Case c;
  c.run.name = "demo";
  c.run.strain = 6.0;
  c.run.average_from = 2.0;
  c.run.output = "out/demo";
  c.domain.size = {60e-6, 60e-6, 150e-6};
  c.domain.cells = {1, 1, 10};
  c.domain.shear_rate = 3000.0;
  c.particles.volume_fraction = 0.45;
  c.lubrication.enabled = true;
  c.output.every = 0.02;
  return c;
}

void validate_case(const Case& c) {
  const auto& r = c.run;
  require(std::isfinite(r.strain) && r.strain > 0, "run.strain", g(r.strain), "expected a strain > 0");
  require(std::isfinite(r.average_from) && r.average_from >= 0 && r.average_from < r.strain, "run.average_from",
          g(r.average_from), fmt::format("expected 0 <= average_from < run.strain = {}", g(r.strain)));
  require(!r.output.empty(), "run.output", "\"\"", "expected a folder path");

  const auto& d = c.domain;
  for (int i = 0; i < 3; ++i)
    require(finite_positive(d.size[i]), fmt::format("domain.size[{}]", i), g(d.size[i]), "expected a length > 0");
  require(d.shear_rate > 0 || finite_positive(d.wall_velocity), "domain.wall_velocity", g(d.wall_velocity),
          "expected a velocity > 0 (or give domain.shear_rate)");
  require(d.shear_rate >= 0 && std::isfinite(d.shear_rate), "domain.shear_rate", g(d.shear_rate), "expected a rate > 0");

  const auto& f = c.fluid;
  require(finite_positive(f.viscosity), "fluid.viscosity", g(f.viscosity), "expected a viscosity > 0");
  require(finite_positive(f.density), "fluid.density", g(f.density), "expected a density > 0");
  require(finite_positive(f.time_step), "fluid.time_step", g(f.time_step), "expected a time step > 0");
  require(f.bg_D >= 0 && f.bg_F >= 0, "fluid.bg_D", g(f.bg_D), "expected Batchelor-Green coefficients >= 0");
  require(!(c.lees_edwards() && f.model == "resolved"), "fluid.model", "\"resolved\"",
          "the resolved fluid is driven by the moving wall, so it needs domain.boundary = \"walls\"; "
          "with domain.boundary = \"lees-edwards\" set fluid.model = \"prescribed\" (or \"none\")");
  // The resolved fluid couples through Di Felice's drag per cell (Eq. 18 with Eqs. 20-23); the
  // Stokes law is a prescribed-flow option for comparisons with codes that have no hindrance.
  require(!(f.model == "resolved" && f.drag != "di-felice"), "fluid.drag", "\"" + f.drag + "\"",
          "the resolved fluid (fluid.model = \"resolved\") uses Di Felice's drag: expected \"di-felice\" there; "
          "fluid.drag = \"stokes\" needs fluid.model = \"prescribed\"");

  const auto& p = c.particles;
  require(std::isfinite(p.volume_fraction) && p.volume_fraction > 0 && p.volume_fraction < 0.74,
          "particles.volume_fraction", g(p.volume_fraction), "expected 0 < phi < 0.74");
  const size_t ns = p.radii.size();
  require(ns == 1 || ns == 2, "particles.radii", fmt::format("{} entries", ns), "expected 1 or 2 species");
  for (size_t i = 0; i < ns; ++i)
    require(finite_positive(p.radii[i]), fmt::format("particles.radii[{}]", i), g(p.radii[i]), "expected a radius > 0");
  require(p.volume_shares.size() == ns, "particles.volume_shares", fmt::format("{} entries", p.volume_shares.size()),
          fmt::format("expected one share per species ({})", ns));
  for (size_t i = 0; i < ns; ++i)
    require(finite_positive(p.volume_shares[i]), fmt::format("particles.volume_shares[{}]", i), g(p.volume_shares[i]),
            "expected a share > 0");
  const double share_sum = std::accumulate(p.volume_shares.begin(), p.volume_shares.end(), 0.0);
  require(std::abs(share_sum - 1.0) < 1e-9, "particles.volume_shares", fmt::format("sum {}", g(share_sum)),
          "expected shares that sum to 1");
  require(p.asperities.size() == ns, "particles.asperities", fmt::format("{} entries", p.asperities.size()),
          fmt::format("expected one asperity half-width per species ({})", ns));
  for (size_t i = 0; i < ns; ++i)
    require(std::isfinite(p.asperities[i]) && p.asperities[i] >= 0 && p.asperities[i] < 0.1 * p.radii[i],
            fmt::format("particles.asperities[{}]", i), g(p.asperities[i]),
            fmt::format("expected 0 <= asperity < 0.1 radius = {}", g(0.1 * p.radii[i])));
  require(finite_positive(p.density), "particles.density", g(p.density), "expected a density > 0");
  require(finite_positive(p.youngs_modulus), "particles.youngs_modulus", g(p.youngs_modulus), "expected Y > 0");
  require(p.poisson_ratio > -1 && p.poisson_ratio < 0.5, "particles.poisson_ratio", g(p.poisson_ratio),
          "expected -1 < nu < 0.5");
  require(p.restitution > 0 && p.restitution <= 1, "particles.restitution", g(p.restitution), "expected 0 < e <= 1");
  require(finite_positive(p.characteristic_velocity), "particles.characteristic_velocity",
          g(p.characteristic_velocity), "expected a velocity > 0");
  require(std::isfinite(p.friction) && p.friction >= 0, "particles.friction", g(p.friction), "expected mu >= 0");
  require(std::isfinite(p.time_step) && p.time_step >= 0, "particles.time_step", g(p.time_step),
          "expected a time step > 0 or \"auto\"");
  require(std::isfinite(p.skin) && p.skin >= 0, "particles.skin", g(p.skin), "expected a length > 0 or \"auto\"");
  if (p.time_step > 0)
    require(f.time_step >= p.time_step * (1 - 1e-9), "fluid.time_step", g(f.time_step),
            fmt::format("expected dt_CFD >= particles.time_step = {}", g(p.time_step)));

  // The box must hold the particles: every periodic length at least 4 of the largest radii
  // (the neighbour cells need 3 per direction) and the wall gap at least 4 of them.
  double a_max = 0;
  for (double a : p.radii) a_max = std::max(a_max, a);
  const char* axis[3] = {"domain.size[0] (Lx)", "domain.size[1] (Ly)", "domain.size[2] (Lz)"};
  for (int i = 0; i < 3; ++i)
    require(d.size[i] >= 4 * a_max, axis[i], g(d.size[i]),
            fmt::format("the box is too small for the particles: expected at least 4 largest radii = {} m", g(4 * a_max)));

  const auto& rp = c.repulsion;
  if (rp.enabled) {
    require(finite_positive(rp.debye_length), "repulsion.debye_length", g(rp.debye_length), "expected a length > 0");
    require(finite_positive(rp.force) || finite_positive(rp.rate_ratio), "repulsion.force", g(rp.force),
            "repulsion is enabled: give repulsion.force (F0 > 0) or repulsion.rate_ratio (> 0)");
    require(rp.tolerance > 0 && rp.tolerance < 1, "repulsion.tolerance", g(rp.tolerance), "expected 0 < tolerance < 1");
  }
  const auto& l = c.lubrication;
  require(std::isfinite(l.outer_cutoff) && l.outer_cutoff > 0 && l.outer_cutoff <= 1, "lubrication.outer_cutoff",
          g(l.outer_cutoff), "expected 0 < outer_cutoff <= 1 (gap over the pair's mean radius)");
  if (l.inner_cutoff > 0)
    require(l.inner_cutoff < l.outer_cutoff, "lubrication.inner_cutoff", g(l.inner_cutoff),
            fmt::format("expected 0 < inner_cutoff < outer_cutoff = {}", g(l.outer_cutoff)));
  if (l.wall_inner_cutoff > 0)
    require(l.wall_inner_cutoff < l.outer_cutoff, "lubrication.wall_inner_cutoff", g(l.wall_inner_cutoff),
            fmt::format("expected 0 < wall_inner_cutoff < outer_cutoff = {}", g(l.outer_cutoff)));

  const auto& o = c.output;
  require(finite_positive(o.every), "output.every", g(o.every), "expected a strain interval > 0");
  require(finite_positive(o.vtk_every), "output.vtk_every", g(o.vtk_every), "expected a strain interval > 0");
  require(std::isfinite(o.checkpoint_every) && o.checkpoint_every >= 0, "output.checkpoint_every",
          g(o.checkpoint_every), "expected a strain interval >= 0");
}

}  // namespace slurry
