#include "slurry/app/bench_systems.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "slurry/analysis/scales.hpp"
#include "slurry/interactions/interaction_model.hpp"
#include "slurry/io/atomic_file.hpp"

namespace slurry::bench {
namespace {

constexpr double kShearRate = 500.0;  // 1/s, Table I
constexpr double kPhi = 0.55;
constexpr double kSkin = 1e-6;        // m: the twins' `neighbor 1e-6 bin`

// The Table I particles and contact model shared by every system.
Case base_case(std::size_t n_particles) {
  Case c;
  c.run.name = "bench";
  c.run.seed = 1;
  const double L = cube_side_for(n_particles);
  c.domain.size = {L, L, L};
  c.domain.cells = {1, 1, 1};
  c.domain.wall_velocity = kShearRate * L;
  c.domain.shear_rate = kShearRate;
  c.particles.volume_fraction = kPhi;
  c.particles.radii = {5e-6, 7e-6};
  c.particles.volume_shares = {0.5, 0.5};
  c.particles.friction = 1.0;
  c.particles.time_step = 1e-8;
  c.particles.skin = kSkin;
  c.fluid.time_step = 1e-7;  // Table I: drag coefficients refreshed every 10 DEM steps
  c.lubrication.enabled = false;
  c.repulsion.enabled = false;
  c.output.profiles = false;
  return c;
}

}  // namespace

double cube_side_for(std::size_t n_particles) {
  // Equal volumes of 5 and 7 um spheres: number fractions v7/(v5+v7) and v5/(v5+v7), so the mean
  // particle volume is 2 v5 v7 / (v5 + v7); n = 4000 gives the 177.4 um cube.
  const double v5 = 4.0 / 3.0 * std::numbers::pi * std::pow(5e-6, 3);
  const double v7 = 4.0 / 3.0 * std::numbers::pi * std::pow(7e-6, 3);
  const double per_particle = 2.0 * v5 * v7 / (v5 + v7);
  return std::cbrt(static_cast<double>(n_particles) * per_particle / kPhi);
}

Case granular_case(std::size_t n_particles) {
  Case c = base_case(n_particles);
  c.run.name = "granular";
  c.domain.boundary = "walls";
  c.fluid.model = "none";
  validate_case(c);
  return c;
}

Case suspension_le_case(std::size_t n_particles) {
  Case c = base_case(n_particles);
  c.run.name = "suspension-le";
  c.domain.boundary = "lees-edwards";
  c.fluid.model = "prescribed";
  c.lubrication.enabled = true;
  // Gaps over the pair's mean radius: 0.01 (a_r + a_s) = 0.02 mean radius (inner), a centre
  // distance of 1.25 (a_r + a_s) = a gap of 0.5 mean radius (outer), as lubricate/poly's
  // cutinner = 1.01 (a_r + a_s), cutoff = 1.25 (a_r + a_s) in the twin.
  c.lubrication.inner_cutoff = 0.02;
  c.lubrication.outer_cutoff = 0.5;
  c.lubrication.walls = false;
  validate_case(c);
  return c;
}

Case suspension_le_stokes_case(std::size_t n_particles) {
  Case c = suspension_le_case(n_particles);
  c.run.name = "suspension-le-stokes";
  c.lubrication.enabled = false;
  c.fluid.drag = "stokes";  // 6 pi eta a (u(z) - v): the twin's fix langevin at T = 0 with temp/deform
  validate_case(c);
  return c;
}

Case suspension_case(double debye_over_a, std::size_t n_particles) {
  Case c = base_case(n_particles);
  c.run.name = fmt::format("suspension-d{:g}", debye_over_a);
  c.domain.boundary = "walls";
  c.fluid.model = "prescribed";
  c.lubrication.enabled = true;  // the paper's cut-offs (asperity contact, 0.05 mean radius)
  c.repulsion.enabled = true;
  c.repulsion.debye_length = debye_over_a * std::sqrt(5e-6 * 7e-6);
  c.repulsion.rate_ratio = 1.0;  // onset of shear thickening (Eq. 52)
  validate_case(c);
  return c;
}

std::vector<BenchSystem> standard_systems(std::size_t n) {
  std::vector<BenchSystem> v;
  // Schedules: 0.05 strain of pre-shear is 10,000 steps at dt = 1e-8 s, 500 1/s.
  v.push_back({"granular", "dry granular shear between walls (Hooke + history, mu = 1), no fluid", true, "",
               granular_case(n), {10000, 20000}, {500, 1000}, true});
  v.push_back({"suspension-le",
               "Lees-Edwards box: contact + friction + lubrication (gaps 0.01..0.25 of the radii sum), prescribed drag",
               true, "", suspension_le_case(n), {10000, 5000}, {200, 300}});
  v.push_back({"suspension-le-stokes",
               "Lees-Edwards box: contact + friction, no lubrication, Stokes drag 6 pi eta a relative to the prescribed "
               "shear",
               true, "", suspension_le_stokes_case(n), {10000, 5000}, {200, 300}});
  for (double d : {0.05, 0.005})
    v.push_back({fmt::format("suspension-d{:g}", d),
                 fmt::format("paper's pair model between walls: contact, friction, lubrication, repulsion (Debye {:g} a, "
                             "gamma-dot/gamma-dot* = 1), prescribed flow",
                             d),
                 true, "", suspension_case(d, n), {10000, 5000}, {200, 300}});
  // (d) The resolved model on a reduced Table I cell: Table I's x-y section, grid spacing and
  // shear rate, a quarter of its height (0.23 x 0.23 x 0.25 mm, 7 x 7 x 8 cells, ~9,500
  // particles); --particles does not scale it.
  Case cfd = Case{};
  cfd.run.name = "cfd-dem";
  cfd.domain.size = {0.23e-3, 0.23e-3, 0.25e-3};
  cfd.domain.cells = {7, 7, 8};
  cfd.domain.shear_rate = 500.0;
  cfd.fluid.model = "resolved";
  cfd.lubrication.enabled = true;
  validate_case(cfd);
  v.push_back({"cfd-dem", "resolved CFD-DEM on a reduced Table I cell (0.23 x 0.23 x 0.25 mm, 7 x 7 x 8 cells)", true,
               "", cfd, {2000, 2000}, {100, 200}});
  // The whole Table I cell (examples/paper/table1.toml: 0.23 x 0.23 x 1 mm, 7 x 7 x 33 cells,
  // ~37,900 particles): issue 8's strong-scaling system (`mpirun -np 2 slurry bench
  // cfd-dem-table1`). Only when named: its packing takes 10-30 s, longer than its timed steps.
  Case table1 = cfd;
  table1.run.name = "cfd-dem-table1";
  table1.domain.size = {0.23e-3, 0.23e-3, 1e-3};
  table1.domain.cells = {7, 7, 33};
  validate_case(table1);
  v.push_back({"cfd-dem-table1", "resolved CFD-DEM on the whole Table I cell (0.23 x 0.23 x 1 mm, 7 x 7 x 33 cells)",
               true, "", table1, {200, 1000}, {20, 50}, false, true});
  return v;
}

void write_lammps_data(const Case& c, const Packing& pk, const std::filesystem::path& data_file) {
  const InteractionModel m = make_interaction_model(c);
  const double Lx = c.domain.size.x, Ly = c.domain.size.y, Lz = c.domain.size.z;
  const bool le = c.lees_edwards();
  const double shift = le ? 0.5 : 0.0;  // LE: box centred on 0 (streaming velocity gamma-dot z)
  const double gd = c.nominal_shear_rate();
  const int ns = c.n_species();

  std::string d = fmt::format("LAMMPS data file written by slurry bench ({}, {} particles)\n\n", c.run.name,
                              pk.position.size());
  d += fmt::format("{} atoms\n{} atom types\n\n", pk.position.size(), ns);
  d += fmt::format("{:.17g} {:.17g} xlo xhi\n", -shift * Lx, (1 - shift) * Lx);
  d += fmt::format("{:.17g} {:.17g} ylo yhi\n", -shift * Ly, (1 - shift) * Ly);
  d += fmt::format("{:.17g} {:.17g} zlo zhi\n", -shift * Lz, (1 - shift) * Lz);
  if (le) d += "0 0 0 xy xz yz\n";
  d += "\nAtoms # sphere: id type diameter density x y z\n\n";
  for (std::size_t i = 0; i < pk.position.size(); ++i) {
    const int s = pk.species[i];
    const Species& sp = m.species[s];
    const double mass = sp.mass * std::pow(pk.radius[i] / sp.radius, 3);
    const double r = pk.radius[i] + sp.asperity;
    const double rho = mass / (4.0 / 3.0 * std::numbers::pi * r * r * r);
    const Vec3& x = pk.position[i];
    d += fmt::format("{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", i + 1, s + 1, 2 * r, rho, x.x - shift * Lx,
                     x.y - shift * Ly, x.z - shift * Lz);
  }
  d += "\nVelocities\n\n";
  for (std::size_t i = 0; i < pk.position.size(); ++i) {
    // slurry starts the particles on the imposed flow; the dry system on the affine profile.
    // Lees-Edwards: LAMMPS' streaming velocity (compute temp/deform, lubricate/poly) is
    // gamma-dot (z - zlo), zero at the box's lower face, where slurry's flow is gamma-dot
    // (z - Lz/2), zero at its middle. The twin therefore runs in a frame moving at
    // +gamma-dot Lz/2 in x: every velocity and the streaming velocity shifted alike, an exact
    // symmetry of the periodic sheared box (relative velocities, forces and stresses unchanged).
    const double vx = gd * pk.position[i].z;
    d += fmt::format("{} {:.17g} 0 0 0 0 0\n", i + 1, vx);
  }
  write_file_atomically(data_file, d);

  // Parameters for the templates. LAMMPS' gran/hooke/history has one k_n and one damping rate
  // gamma_n (1/s, multiplied by m*) for all pairs: the 5-5 um pair's values (the commonest);
  // LIGGGHTS computes every pair's own from the material properties, as slurry does.
  const PairConstants& k00 = m.pair[0][0];
  std::string v = fmt::format("# written by slurry bench for {} (SI units)\n", c.run.name);
  v += fmt::format("variable Lx equal {:.17g}\nvariable Ly equal {:.17g}\nvariable Lz equal {:.17g}\n", Lx, Ly, Lz);
  v += fmt::format("variable shear_rate equal {:.17g}\n", gd);
  v += fmt::format("variable wall_velocity equal {:.17g}\n", gd * Lz);
  v += fmt::format("variable dt equal {:.17g}\n", resolve_time_step(c));
  v += fmt::format("variable skin equal {:.17g}\n", c.particles.skin);
  v += fmt::format("variable kn equal {:.17g}\n", k00.k_n);
  v += fmt::format("variable kt equal {:.17g}\n", k00.k_t);
  v += fmt::format("variable gamma_n equal {:.17g}\n", k00.gamma_n / k00.m_eff);
  const PairConstants& w0 = m.wall[0];  // the 5 um sphere against a wall (R* = a, m* = m)
  v += fmt::format("variable kn_wall equal {:.17g}\n", w0.k_n);
  v += fmt::format("variable kt_wall equal {:.17g}\n", w0.k_t);
  v += fmt::format("variable gamma_n_wall equal {:.17g}\n", w0.gamma_n / w0.m_eff);
  v += fmt::format("variable friction equal {:.17g}\n", c.particles.friction);
  v += fmt::format("variable youngs equal {:.17g}\nvariable poisson equal {:.17g}\n", c.particles.youngs_modulus,
                   c.particles.poisson_ratio);
  v += fmt::format("variable restitution equal {:.17g}\nvariable vchar equal {:.17g}\n", c.particles.restitution,
                   c.particles.characteristic_velocity);
  v += fmt::format("variable viscosity equal {:.17g}\n", c.fluid.viscosity);
  // Stokes drag as LAMMPS' fix langevin at T = 0, F = -(m/damp)(v - v_stream): damp per species
  // m/(6 pi eta a) (slurry's mass and radius, without the asperity); `scale TYPE RATIO`
  // multiplies damp by RATIO (checked against lmp 20220106), so type s takes
  // damp_s/damp_1.
  for (int s = 0; s < ns; ++s) {
    const Species& sp = m.species[s];
    const double damp = sp.mass / (6.0 * std::numbers::pi * c.fluid.viscosity * sp.radius);
    const double damp1 = m.species[0].mass / (6.0 * std::numbers::pi * c.fluid.viscosity * m.species[0].radius);
    v += fmt::format("variable stokes_damp_{} equal {:.17g}\nvariable stokes_scale_{} equal {:.17g}\n", s + 1, damp,
                     s + 1, damp / damp1);
  }
  for (int r = 0; r < ns; ++r)
    for (int s = r; s < ns; ++s) {
      const double sum = m.species[r].radius + m.species[s].radius;
      // Centre distances for lubricate/poly: inner and outer gaps over the mean radius -> r.
      const double inner = sum + c.lubrication.inner_cutoff * 0.5 * sum;
      const double outer = sum + c.lubrication.outer_cutoff * 0.5 * sum;
      v += fmt::format("variable lub_inner_{}{} equal {:.17g}\nvariable lub_outer_{}{} equal {:.17g}\n", r + 1, s + 1,
                       inner, r + 1, s + 1, outer);
    }
  std::filesystem::path vars = data_file;
  vars += ".vars";
  write_file_atomically(vars, v);
}

}  // namespace slurry::bench
