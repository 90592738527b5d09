#pragma once
// The files of a run folder: timeseries.csv, profiles.csv, summary.json (DESIGN.md §1).
#include <filesystem>
#include <string>
#include <vector>

#include "slurry/rheology/field_profile.hpp"
#include "slurry/rheology/profiles.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {

// Relative-viscosity contributions of one sample: stress / (eta_e gamma-dot).
struct ViscositySample {
  double strain = 0;
  double fluid = 0, contact = 0, repulsion = 0, lubrication = 0;
  double total() const { return fluid + contact + repulsion + lubrication; }
  double wall = 0;  // eta_r from the top wall's shear stress
  double wall_bottom = 0;  // eta_r from the bottom wall's shear stress
  // Resolved fluid: the domain mean of the viscosity field (Eq. 47) and its rate-weighted ratio
  // (NaN when there is none: written as an empty field).
  double field = 0, field_ratio = 0;
  // The step-to-step alternation of the lubrication stress over the sample's window (relative).
  double lubrication_alternation = 0;
};

std::string timeseries_header();
std::string timeseries_row(const StressSample& s, const ViscositySample& v);

// profiles.csv: z, fluid and solid x-velocity, solid shear rate, phi, per z-bin (time-averaged).
// With the per-bin pair shear stresses and the fluid's (uniform) eta_BG gamma-dot, the local
// relative viscosity over eta_e and the nominal shear rate.
// With a FieldProfile (resolved fluid), three more columns from the grid's layers:
// shear_rate_fluid (d<u>_e,x/dz), shear_rate_suspension (du_m,x/dz) and eta_r_field (Eq. 47).
std::string profiles_csv(const SolidProfile& solid, const std::vector<double>& fluid_ux, double Lz,
                         const std::vector<double>& fluid_shear_stress, double eta_gamma_dot,
                         const FieldProfile* field = nullptr);

}  // namespace slurry
