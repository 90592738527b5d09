// The viscosity field of Eqs. (46)-(48) per cell against fields with a known answer.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "slurry/fluid/mixture_viscosity.hpp"
#include "slurry/rheology/viscosity_field.hpp"

using namespace slurry;

namespace {

struct Grid {
  int nx = 3, ny = 2, nz = 5;
  Vec3 h{10e-6, 10e-6, 10e-6};
  std::size_t cells() const { return static_cast<std::size_t>(nx) * ny * nz; }
  double zc(int k) const { return (k + 0.5) * h.z; }
};

// Simple shear u_x = G_e z (fluid), G_p z (solid) on every cell; the pair stress has only
// sigma_xz = sigma_zx = S.
ViscosityField shear_field(const Grid& g, double eps, double Ge, double Gp, double S, std::vector<double>& store_eps,
                           std::vector<Vec3>& ue, std::vector<Vec3>& up, std::vector<double>& stress) {
  store_eps.assign(g.cells(), eps);
  ue.resize(g.cells());
  up.resize(g.cells());
  stress.assign(9 * g.cells(), 0.0);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = i + g.nx * (j + g.ny * static_cast<std::size_t>(k));
        ue[c] = {Ge * g.zc(k), 0, 0};
        up[c] = {Gp * g.zc(k), 0, 0};
        stress[9 * c + 2] = S;  // (0, 2)
        stress[9 * c + 6] = S;  // (2, 0)
      }
  ViscosityFieldInput in;
  in.nx = g.nx;
  in.ny = g.ny;
  in.nz = g.nz;
  in.h = g.h;
  in.void_fraction = store_eps;
  in.fluid_velocity = ue;
  in.solid_velocity = up;
  in.particle_stress = stress;
  in.eta_e = 1e-3;
  const double Lz = g.nz * g.h.z;
  const double Gm = eps * Ge + (1 - eps) * Gp;
  in.top_wall_velocity = {Gm * Lz, 0, 0};
  return viscosity_field(in);
}

}  // namespace

TEST(ViscosityField, SimpleShearGivesStressOverRateInEveryCellWallLayersIncluded) {
  const Grid g;
  std::vector<double> e, s;
  std::vector<Vec3> ue, up;
  const double G = 500, S = 2.0, eps = 0.6;
  const ViscosityField f = shear_field(g, eps, G, G, S, e, ue, up, s);
  const double expected = batchelor_green_viscosity(1 - eps, 1e-3, 2.5, 7.6) / 1e-3 + S / (G * 1e-3);
  for (std::size_t c = 0; c < g.cells(); ++c) {
    EXPECT_NEAR(f.eta[c], expected, 1e-9 * expected) << "cell " << c;
    EXPECT_NEAR(f.shear_rate[c], G, 1e-9 * G);  // Eq. (48): |gd| of simple shear is G
  }
  EXPECT_NEAR(f.mean_eta, expected, 1e-9 * expected);
  EXPECT_NEAR(f.ratio_eta, expected, 1e-9 * expected);
  for (int k = 0; k < g.nz; ++k) {
    EXPECT_NEAR(f.layer_fluid_shear_rate[k], G, 1e-9 * G);
    EXPECT_NEAR(f.layer_phi[k], 1 - eps, 1e-12);
    EXPECT_NEAR(f.layer_solid_ux[k], G * g.zc(k), 1e-12);
  }
}

TEST(ViscosityField, SuspensionRateIsTheVolumeWeightedVelocityGradient) {
  // Interphase slip: fluid sheared at G, solid at 2 G, eps = 0.5: u_m = 1.5 G z. The fluid stress
  // is eta_BG G (its own gradient), the pair stress S: eta = (eta_BG G + S) / (1.5 G).
  const Grid g;
  std::vector<double> e, s;
  std::vector<Vec3> ue, up;
  const double G = 800, S = 1.0, eps = 0.5;
  const ViscosityField f = shear_field(g, eps, G, 2 * G, S, e, ue, up, s);
  const double eta_bg = batchelor_green_viscosity(1 - eps, 1e-3, 2.5, 7.6);
  const double expected = (eta_bg * G + S) / (1.5 * G) / 1e-3;
  // The wall layers see the wall velocity of u_m, which fits u_m but not u_e: skip them.
  for (int k = 1; k + 1 < g.nz; ++k) {
    EXPECT_NEAR(f.layer_eta[k], expected, 1e-9 * expected) << "layer " << k;
    EXPECT_NEAR(f.layer_suspension_shear_rate[k], 1.5 * G, 1e-9 * G);
  }
}

TEST(ViscosityField, CellsWithoutShearHaveNoViscosityAndDoNotEnterTheMean) {
  Grid g;
  g.nz = 1;
  std::vector<double> eps(g.cells(), 1.0), stress(9 * g.cells(), 0.0);
  std::vector<Vec3> ue(g.cells()), up(g.cells());
  ViscosityFieldInput in;
  in.nx = g.nx;
  in.ny = g.ny;
  in.nz = g.nz;
  in.h = g.h;
  in.void_fraction = eps;
  in.fluid_velocity = ue;
  in.solid_velocity = up;
  in.particle_stress = stress;
  const ViscosityField f = viscosity_field(in);  // fluid at rest between walls at rest
  for (double v : f.eta) EXPECT_TRUE(std::isnan(v));
  EXPECT_TRUE(std::isnan(f.mean_eta));
  EXPECT_TRUE(std::isnan(f.ratio_eta));
}
