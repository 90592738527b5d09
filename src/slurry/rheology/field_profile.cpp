#include "slurry/rheology/field_profile.hpp"

#include <fmt/format.h>

#include <cmath>

namespace slurry {

void FieldProfile::add(const ViscosityField& f, const std::vector<double>& fluid_shear) {
  const std::size_t n = f.layer_fluid_ux.size();
  if (fluid_ux_.size() != n)
    for (auto* v : {&fluid_ux_, &solid_ux_, &fluid_sr_, &susp_sr_, &sr_, &phi_, &eta_, &eta_n_, &tau_}) v->assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    fluid_ux_[k] += f.layer_fluid_ux[k];
    solid_ux_[k] += f.layer_solid_ux[k];
    fluid_sr_[k] += f.layer_fluid_shear_rate[k];
    susp_sr_[k] += f.layer_suspension_shear_rate[k];
    sr_[k] += f.layer_shear_rate[k];
    phi_[k] += f.layer_phi[k];
    if (k < fluid_shear.size()) tau_[k] += fluid_shear[k];
    if (std::isfinite(f.layer_eta[k])) {
      eta_[k] += f.layer_eta[k];
      eta_n_[k] += 1;
    }
  }
  samples_ += 1;
}

std::string field_snapshot_csv(const ViscosityField& f, double Lz, double strain, double nominal_shear_rate,
                               double wall_velocity) {
  std::string out = fmt::format("# instantaneous layer profiles at strain {:.6g}; nominal shear rate {:.6g} 1/s, "
                                "top wall velocity {:.6g} m/s\n",
                                strain, nominal_shear_rate, wall_velocity);
  out += "z,u_x_fluid,u_x_solid,shear_rate_fluid,shear_rate_suspension,shear_rate_eq48,phi,eta_r_field\n";
  const std::size_t n = f.layer_fluid_ux.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double z = (static_cast<double>(k) + 0.5) * Lz / static_cast<double>(n);
    out += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{}\n", z, f.layer_fluid_ux[k], f.layer_solid_ux[k],
                       f.layer_fluid_shear_rate[k], f.layer_suspension_shear_rate[k], f.layer_shear_rate[k], f.layer_phi[k],
                       std::isfinite(f.layer_eta[k]) ? fmt::format("{:.6g}", f.layer_eta[k]) : std::string());
  }
  return out;
}

}  // namespace slurry
