#include "slurry/rheology/viscosity_field.hpp"

#include <array>
#include <cmath>
#include <limits>

#include "slurry/core/error.hpp"
#include "slurry/fluid/mixture_viscosity.hpp"

namespace slurry {
namespace {

using Grad = std::array<std::array<double, 3>, 3>;  // g[i][j] = d u_j / d x_i

double comp(const Vec3& v, int d) { return d == 0 ? v.x : (d == 1 ? v.y : v.z); }

// Derivative at x1 of the parabola through (x0, f0), (x1, f1), (x2, f2).
double parabola_slope(double x0, double f0, double x1, double f1, double x2, double f2) {
  return f0 * (x1 - x2) / ((x0 - x1) * (x0 - x2)) + f1 * (2 * x1 - x0 - x2) / ((x1 - x0) * (x1 - x2)) +
         f2 * (x1 - x0) / ((x2 - x0) * (x2 - x1));
}

// Gradient of a cell-centred field u at cell (i, j, k): periodic in x, y; walls in z.
template <class Field>
Grad gradient(const ViscosityFieldInput& in, const Field& u, int i, int j, int k) {
  Grad g{};
  const auto at = [&](int a, int b, int c) { return u((a + in.nx) % in.nx, (b + in.ny) % in.ny, c); };
  for (int d = 0; d < 3; ++d) {
    g[0][d] = in.nx > 1 ? (comp(at(i + 1, j, k), d) - comp(at(i - 1, j, k), d)) / (2 * in.h.x) : 0.0;
    g[1][d] = in.ny > 1 ? (comp(at(i, j + 1, k), d) - comp(at(i, j - 1, k), d)) / (2 * in.h.y) : 0.0;
    // z: cell centres at (k + 1/2) h, the walls at 0 and nz h.
    const double hz = in.h.z, zc = (k + 0.5) * hz;
    const double z_lo = k == 0 ? 0.0 : zc - hz, z_hi = k + 1 == in.nz ? in.nz * hz : zc + hz;
    const double f_lo = k == 0 ? comp(in.bottom_wall_velocity, d) : comp(at(i, j, k - 1), d);
    const double f_hi = k + 1 == in.nz ? comp(in.top_wall_velocity, d) : comp(at(i, j, k + 1), d);
    g[2][d] = parabola_slope(z_lo, f_lo, zc, comp(at(i, j, k), d), z_hi, f_hi);
  }
  return g;
}

}  // namespace

ViscosityField viscosity_field(const ViscosityFieldInput& in) {
  const std::size_t cells = static_cast<std::size_t>(in.nx) * in.ny * in.nz;
  if (in.void_fraction.size() != cells || in.fluid_velocity.size() != cells || in.solid_velocity.size() != cells ||
      in.particle_stress.size() != 9 * cells)
    throw RuntimeFailure("viscosity_field: field sizes do not match the grid");
  const auto idx = [&](int i, int j, int k) {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(in.nx) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(in.ny) * k);
  };
  const auto fluid = [&](int i, int j, int k) { return in.fluid_velocity[idx(i, j, k)]; };
  const auto mixture = [&](int i, int j, int k) {
    const std::size_t c = idx(i, j, k);
    const double e = in.void_fraction[c];
    return e * in.fluid_velocity[c] + (1 - e) * in.solid_velocity[c];
  };

  ViscosityField out;
  out.eta.assign(cells, std::numeric_limits<double>::quiet_NaN());
  out.shear_rate.assign(cells, 0.0);
  for (auto* v : {&out.layer_eta, &out.layer_shear_rate, &out.layer_fluid_shear_rate, &out.layer_suspension_shear_rate,
                  &out.layer_fluid_ux, &out.layer_solid_ux, &out.layer_phi})
    v->assign(in.nz, 0.0);
  std::vector<double> layer_eta_cells(in.nz, 0.0);
  double sum_eta = 0, sum_work = 0, sum_gg = 0;
  long n_eta = 0;
  for (int k = 0; k < in.nz; ++k)
    for (int j = 0; j < in.ny; ++j)
      for (int i = 0; i < in.nx; ++i) {
        const std::size_t c = idx(i, j, k);
        const double phi = 1 - in.void_fraction[c];
        const Grad ge = gradient(in, fluid, i, j, k), gm = gradient(in, mixture, i, j, k);
        // gd = grad u + grad u^T; deviatoric parts (the pressures drop out of tau).
        double gd_e[3][3], gd_m[3][3], s[3][3];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            gd_e[a][b] = ge[a][b] + ge[b][a];
            gd_m[a][b] = gm[a][b] + gm[b][a];
          }
        const double eta_bg = batchelor_green_viscosity(phi, in.eta_e, in.bg_D, in.bg_F);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) s[a][b] = eta_bg * gd_e[a][b] + in.particle_stress[9 * c + 3 * a + b];
        const double tr_s = (s[0][0] + s[1][1] + s[2][2]) / 3, tr_g = (gd_m[0][0] + gd_m[1][1] + gd_m[2][2]) / 3;
        double work = 0, gg = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            const double tau = s[a][b] - (a == b ? tr_s : 0.0);
            const double g = gd_m[a][b] - (a == b ? tr_g : 0.0);
            work += tau * g;
            gg += g * g;
          }
        out.shear_rate[c] = std::sqrt(0.5 * gg);
        if (gg > 0) {
          out.eta[c] = std::abs(work) / gg / in.eta_e;
          sum_eta += out.eta[c];
          ++n_eta;
          out.layer_eta[k] += out.eta[c];
          layer_eta_cells[k] += 1;
        }
        sum_work += std::abs(work);
        sum_gg += gg;
        out.layer_shear_rate[k] += out.shear_rate[c];
        out.layer_fluid_shear_rate[k] += ge[2][0];
        out.layer_suspension_shear_rate[k] += gm[2][0];
        out.layer_fluid_ux[k] += in.fluid_velocity[c].x;
        out.layer_solid_ux[k] += phi * in.solid_velocity[c].x;
        out.layer_phi[k] += phi;
      }
  const double per_layer = static_cast<double>(in.nx) * in.ny;
  for (int k = 0; k < in.nz; ++k) {
    out.layer_eta[k] = layer_eta_cells[k] > 0 ? out.layer_eta[k] / layer_eta_cells[k] : std::numeric_limits<double>::quiet_NaN();
    out.layer_shear_rate[k] /= per_layer;
    out.layer_fluid_shear_rate[k] /= per_layer;
    out.layer_suspension_shear_rate[k] /= per_layer;
    out.layer_fluid_ux[k] /= per_layer;
    // solid-volume weighted: the sum of phi over the layer is layer_phi before its division
    out.layer_solid_ux[k] = out.layer_phi[k] > 0 ? out.layer_solid_ux[k] / out.layer_phi[k] : 0.0;
    out.layer_phi[k] /= per_layer;
  }
  out.mean_eta = n_eta > 0 ? sum_eta / static_cast<double>(n_eta) : std::numeric_limits<double>::quiet_NaN();
  out.ratio_eta = sum_gg > 0 ? sum_work / sum_gg / in.eta_e : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace slurry
