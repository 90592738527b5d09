#include "slurry/io/run_outputs.hpp"

#include <fmt/format.h>

#include <cmath>

namespace slurry {

std::string timeseries_header() {
  return "strain,time,eta_r,eta_fluid,eta_contact,eta_repulsion,eta_lubrication,eta_r_wall,eta_r_wall_bottom,"
         "eta_r_field,eta_r_field_ratio,"
         "sigma_xz_contact,sigma_xz_repulsion,sigma_xz_lubrication,sigma_xz_fluid,"
         "pressure_contact,pressure_repulsion,pressure_lubrication,"
         "wall_top_shear,wall_bottom_shear,contacts_per_particle,wall_contacts,kinetic_energy,max_overlap,lubrication_alternation\n";
}

std::string timeseries_row(const StressSample& s, const ViscositySample& v) {
  auto pressure = [&](Contribution c) { return -(s.sigma[c](0, 0) + s.sigma[c](1, 1) + s.sigma[c](2, 2)) / 3.0; };
  const auto opt = [](double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : std::string(); };
  return fmt::format("{:.6g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
                     "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                     s.strain, s.time, v.total(), v.fluid, v.contact, v.repulsion, v.lubrication, v.wall, v.wall_bottom,
                     opt(v.field), opt(v.field_ratio),
                     s.shear(kContact), s.shear(kRepulsion), s.shear(kLubrication), s.fluid_shear_stress,
                     pressure(kContact), pressure(kRepulsion), pressure(kLubrication), s.wall_top_shear,
                     s.wall_bottom_shear, s.contacts_per_particle, s.wall_contacts, s.kinetic_energy, s.max_overlap,
                     v.lubrication_alternation);
}

std::string profiles_csv(const SolidProfile& solid, const std::vector<double>& fluid_ux, double Lz,
                         const std::vector<double>& fluid_shear_stress, double eta_gamma_dot,
                         const FieldProfile* field) {
  std::string out =
      "z,u_x_fluid,u_x_solid,shear_rate_solid,phi,sigma_xz_contact,sigma_xz_repulsion,sigma_xz_lubrication,"
      "sigma_xz_fluid,eta_r_local";
  out += field ? ",shear_rate_fluid,shear_rate_suspension,eta_r_field\n" : "\n";
  const int nb = solid.bins();
  const double dz = Lz / nb;
  for (int b = 0; b < nb; ++b) {
    // central differences inside, one-sided at the ends
    const int lo = std::max(0, b - 1), hi = std::min(nb - 1, b + 1);
    const double gd = hi > lo ? (solid.velocity_x(hi) - solid.velocity_x(lo)) / ((hi - lo) * dz) : 0.0;
    const double sc = solid.shear_stress(b, kContact), sr = solid.shear_stress(b, kRepulsion),
                 sl = solid.shear_stress(b, kLubrication);
    out += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}", solid.z_center(b),
                       fluid_ux[b], solid.velocity_x(b), gd, solid.phi(b), sc, sr, sl, fluid_shear_stress[b],
                       (sc + sr + sl + fluid_shear_stress[b]) / eta_gamma_dot);
    if (field) {
      const int k = std::min(field->layers() - 1, b * field->layers() / nb);
      out += fmt::format(",{:.9g},{:.9g},{:.6g}", field->fluid_shear_rate(k), field->suspension_shear_rate(k), field->eta(k));
    }
    out += "\n";
  }
  return out;
}

}  // namespace slurry
