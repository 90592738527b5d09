#include "slurry/interactions/interaction_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include <stdexcept>

#include "slurry/core/error.hpp"
#include "slurry/interactions/contact_parameters.hpp"

namespace slurry {
namespace {

// The paper's scalar radius for a bidisperse system is the geometric mean (DESIGN.md §3).
double geometric_radius(const Case& c) {
  double p = 1;
  for (double a : c.particles.radii) p *= a;
  return std::pow(p, 1.0 / static_cast<double>(c.particles.radii.size()));
}

// Sphere-wall regularisation gap. "auto": the gap at which the wall's leading squeeze damping
// 6 pi eta a^2/h equals that of two spheres of the species at their own asperity contact,
// 6 pi eta (a/2)^2/(2 asperity), i.e. h = 8 asperity. See docs/physics.md (Deviations).
double wall_lubrication_h_min(const Case& c, const Species& s) {
  if (c.lubrication.wall_inner_cutoff > 0) return c.lubrication.wall_inner_cutoff * s.radius;
  return std::max(8.0 * s.asperity, 1e-6 * s.radius);
}

}  // namespace

double repulsive_force_at_contact(const Case& c) {
  if (!c.repulsion.enabled) return 0.0;
  if (c.repulsion.force > 0) return c.repulsion.force;
  return repulsive_force_for_rate_ratio(c.repulsion.rate_ratio, c.nominal_shear_rate(), c.fluid.viscosity,
                                        geometric_radius(c), c.particles.volume_fraction);
}

InteractionModel make_interaction_model(const Case& c) {
  InteractionModel m;
  m.viscosity = c.fluid.viscosity;
  const auto& p = c.particles;
  for (int i = 0; i < c.n_species(); ++i) m.species.push_back(Species::make(p.radii[i], p.asperities[i], p.density));
  const double y_eff = effective_youngs_modulus(p.youngs_modulus, p.poisson_ratio);
  const double F0 = repulsive_force_at_contact(c);
  const double eta = c.fluid.viscosity;

  auto fill_lubrication = [&](PairConstants& k, double mean_radius, double h_min) {
    k.lubrication = c.lubrication.enabled;
    k.lub_h_min = h_min;
    k.lub_h_max = c.lubrication.outer_cutoff * mean_radius;
    k.lub_damping = 6.0 * std::numbers::pi * eta * k.r_eff * k.r_eff / h_min;
  };
  auto finish = [&](PairConstants& k) {
    k.reach = k.contact_gap;
    if (k.repulsion) k.reach = std::max(k.reach, k.rep.h_cut);
    if (k.lubrication) k.reach = std::max(k.reach, k.lub_h_max);
  };

  for (int r = 0; r < c.n_species(); ++r) {
    for (int s = 0; s < c.n_species(); ++s) {
      const Species &a = m.species[r], &b = m.species[s];
      PairConstants& k = m.pair[r][s];
      k.r_eff = effective(a.radius, b.radius);
      k.m_eff = effective(a.mass, b.mass);
      k.contact_gap = a.asperity + b.asperity;
      k.k_n = hooke_stiffness(k.r_eff, k.m_eff, y_eff, p.characteristic_velocity);
      k.gamma_n = hooke_damping(k.m_eff, k.k_n, p.restitution);
      k.k_t = k.k_n;  // the paper's k_t = k_n
      k.friction = p.friction;
      k.repulsion = c.repulsion.enabled;
      if (k.repulsion) k.rep = RepulsionParameters::make(F0, c.repulsion.debye_length, k.contact_gap, c.repulsion.tolerance);
      const double mean_radius = 0.5 * (a.radius + b.radius);
      const double h_min = c.lubrication.inner_cutoff > 0 ? c.lubrication.inner_cutoff * mean_radius
                                                          : std::max(k.contact_gap, 1e-6 * mean_radius);
      fill_lubrication(k, mean_radius, h_min);
      if (k.lubrication) {
        try {
          k.lub_pair = make_lubrication_pair_constants(a.radius, b.radius, eta, k.lub_h_min, k.lub_h_max);
        } catch (const std::invalid_argument& e) {
          throw InputError("lubrication.inner_cutoff", fmt::format("h_min = {:g} m for the {:g}-{:g} m pair", k.lub_h_min, a.radius, b.radius),
                           std::string("expected 0 < h_min < h_max (outer_cutoff): ") + e.what());
        }
      }
      finish(k);
      m.max_pair_reach = std::max(m.max_pair_reach, k.reach);
    }
    // Against a flat wall: R* = a, m* = m; the wall has no asperity of its own.
    const Species& a = m.species[r];
    PairConstants& w = m.wall[r];
    w.r_eff = a.radius;
    w.m_eff = a.mass;
    w.contact_gap = a.asperity;
    w.k_n = hooke_stiffness(w.r_eff, w.m_eff, y_eff, p.characteristic_velocity);
    w.gamma_n = hooke_damping(w.m_eff, w.k_n, p.restitution);
    w.k_t = w.k_n;
    w.friction = p.friction;
    w.repulsion = c.repulsion.enabled && c.repulsion.walls;
    if (w.repulsion) w.rep = RepulsionParameters::make(F0, c.repulsion.debye_length, w.contact_gap, c.repulsion.tolerance);
    fill_lubrication(w, a.radius, wall_lubrication_h_min(c, a));
    w.lubrication = c.lubrication.enabled && c.lubrication.walls;
    if (w.lubrication) {
      try {
        w.lub_wall = make_lubrication_wall_constants(a.radius, eta, w.lub_h_min, w.lub_h_max);
      } catch (const std::invalid_argument& e) {
        throw InputError("lubrication.wall_inner_cutoff", fmt::format("h_min = {:g} m for a = {:g} m", w.lub_h_min, a.radius),
                         std::string("expected 0 < h_min < h_max (outer_cutoff): ") + e.what());
      }
    }
    finish(w);
  }
  return m;
}

}  // namespace slurry
