// Lees-Edwards boundaries: a pair straddling (and crossing) the sheared z-face behaves exactly
// as the same pair in the interior, contact history included; the stress does not depend on
// the accumulated offset.
#include <gtest/gtest.h>

#include <cmath>

#include "support/two_body.hpp"

using namespace slurry;
using slurry::test::Body;

namespace {

Case le_case() {
  Case c = slurry::test::dry_case(2e-11);
  c.domain.boundary = "lees-edwards";
  c.domain.shear_rate = 1000.0;  // U = gamma-dot Lz = 0.06 m/s between images
  c.particles.friction = 0.5;
  c.repulsion.enabled = true;
  c.repulsion.force = 1e-8;
  c.repulsion.debye_length = 20e-9;
  c.lubrication.enabled = true;
  c.fluid.model = "none";
  return c;
}

// Force on particle id 0 over `steps` steps. r starts at z_r; s sits above r at centre
// distance a_r + a_s + h0 along the direction (sin t, 0, cos t); when s would leave the box it
// is stored as its image below (x - offset, z - Lz, v_x - U), which must change nothing.
std::vector<Vec3> pair_history(double z_r, double vz, int steps) {
  const Case c = le_case();
  const double a_r = 5e-6, a_s = 7e-6, h0 = 6e-9 - 1.5e-9, th = 0.4;
  const double Lz = c.domain.size.z, U = c.nominal_shear_rate() * Lz;
  const Vec3 k{std::sin(th), 0, std::cos(th)};
  Vec3 xr{20e-6, 30e-6, z_r}, xs = xr + (a_r + a_s + h0) * k;
  Vec3 vr{0.002, 0.001, vz}, vs{-0.002, 0.0, vz};
  if (xs.z >= Lz) {
    xs.z -= Lz;  // offset is 0 at t = 0
    vs.x -= U;
  }
  Simulation sim = slurry::test::make_sim(c, {Body{xr, vr, {0, 1e3, 0}, 0}, Body{xs, vs, {0, -2e3, 0}, 1}});
  std::vector<Vec3> f;
  for (int s = 0; s < steps; ++s) {
    sim.step();
    f.push_back(sim.particles().force(slurry::test::index_of(sim, 0)));
  }
  return f;
}

double max_rel_diff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double m = 0, scale = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    m = std::max(m, norm(a[i] - b[i]));
    scale = std::max(scale, norm(a[i]));
  }
  return m / scale;
}

}  // namespace

TEST(LeesEdwards, PairStraddlingTheShearedFaceMatchesTheInterior) {
  const Case c = le_case();
  const auto interior = pair_history(20e-6, 0.0, 3000);
  const auto straddling = pair_history(c.domain.size.z - 4e-6, 0.0, 3000);
  double fmax = 0;
  for (const auto& f : interior) fmax = std::max(fmax, norm(f));
  EXPECT_GT(fmax, 1e-7);  // the contact is loaded (spring, friction, repulsion, lubrication)
  EXPECT_LT(max_rel_diff(interior, straddling), 1e-6);
}

TEST(LeesEdwards, ParticleCrossingKeepsItsContactHistory) {
  const Case c = le_case();
  // Both move up at 1 m/s: r crosses z = Lz (and is remapped) while in sliding contact.
  const double z0 = c.domain.size.z - 1e-6;
  const auto interior = pair_history(20e-6, 1.0, 4000);
  const auto crossing = pair_history(z0, 1.0, 4000);
  EXPECT_LT(max_rel_diff(interior, crossing), 1e-6);
}

TEST(LeesEdwards, StressIndependentOfTheAccumulatedOffset) {
  Case c = le_case();
  c.domain.size = {60e-6, 60e-6, 60e-6};
  c.particles.volume_fraction = 0.45;
  c.fluid.model = "prescribed";
  c.particles.time_step = 1e-9;
  c.fluid.time_step = 1e-9;
  const Packing pk = Simulation::make_packing(c);
  auto stress_at = [&](double offset) {
    Simulation sim(c, pk);
    Box& box = const_cast<Box&>(sim.box());
    box.le_offset = offset;
    sim.compute_forces(nullptr, nullptr);  // lists are rebuilt below if needed
    PairTally t;
    sim.compute_forces(&t, nullptr);
    return t;
  };
  // Offsets that differ by whole box lengths give the same images.
  const PairTally a = stress_at(7e-6), b = stress_at(7e-6 + 60e-6), d = stress_at(7e-6 + 120e-6 - 1e-22);
  for (int k = 0; k < 9; ++k) {
    const double s = std::abs(a.virial[kContact].v[k]) + std::abs(a.virial[kRepulsion].v[k]) + 1e-30;
    EXPECT_NEAR(a.virial[kRepulsion].v[k], b.virial[kRepulsion].v[k], 1e-9 * s);
    EXPECT_NEAR(a.virial[kRepulsion].v[k], d.virial[kRepulsion].v[k], 1e-9 * s);
  }
  EXPECT_GT(std::abs(a.virial[kRepulsion](2, 2)), 0.0);
}

TEST(BoxWrap, GivesTheFloorFormulaForCentresInsideNearAndFarOutside) {
  // Box::wrap skips the division and floor for a centre already in [0, L) (most of them, at every
  // coupling of the resolved fluid); the result must be x - L floor(x / L) with the upper-edge
  // round-off fix, bit for bit, inside, just outside, several periods out, at the edges, and
  // through a Lees-Edwards crossing in z. A fast path that kept a centre at L or beyond, or
  // wrapped one inside, fails it.
  slurry::Box box;
  box.set_size({3.7e-5, 2.9e-5, 4.1e-5});
  box.lees_edwards = true;
  box.le_offset = 1.3e-5;
  box.le_velocity = 0.02;
  auto reference = [](double v, double L) {
    v -= L * std::floor(v / L);
    if (v >= L) v -= L;
    return v;
  };
  const double Lx = box.L.x, Ly = box.L.y;
  const double xs[] = {0.0, 1e-9, 0.5 * Lx, Lx * (1 - 1e-16), Lx, Lx + 1e-12, 2 * Lx - 1e-9, -1e-12, -0.3 * Lx,
                       -Lx, 5.25 * Lx, -4.5 * Lx, std::nextafter(Lx, 0.0), std::nextafter(0.0, -1.0)};
  const double zs[] = {0.5 * box.L.z, -1e-9, box.L.z + 1e-9};
  int checked = 0;
  for (double x : xs)
    for (double z : zs) {
      const double y = x * (Ly / Lx);
      double wx = x, wy = y, wz = z, dvx = 0;
      box.wrap(wx, wy, wz, dvx);
      double ex = x, ez = z, edv = 0;
      if (z >= box.L.z) { ez -= box.L.z; ex -= box.le_offset; edv = -box.le_velocity; }
      else if (z < 0) { ez += box.L.z; ex += box.le_offset; edv = box.le_velocity; }
      EXPECT_EQ(wx, reference(ex, Lx)) << x << " " << z;
      EXPECT_EQ(wy, reference(y, Ly)) << y;
      EXPECT_EQ(wz, ez);
      EXPECT_EQ(dvx, edv);
      EXPECT_TRUE(wx >= 0 && wx < Lx && wy >= 0 && wy < Ly) << x << " " << y;
      ++checked;
    }
  EXPECT_EQ(checked, 42);
}
