#include "slurry/core/parallel.hpp"
#include "slurry/sim/simulation.hpp"
#include "slurry/sim/step_clock.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>

#include "slurry/analysis/scales.hpp"
#include "slurry/core/error.hpp"
#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/domain/decomposition.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/neighbors/particle_halo.hpp"
#include "slurry/particles/integrator.hpp"
#include "slurry/particles/packing_request.hpp"

namespace slurry {
namespace {

Packing read_packing_file(const Case& c) {
  std::ifstream in(c.run.packing);
  if (!in) throw InputError("run.packing", "\"" + c.run.packing + "\"", "cannot open the file; expected \"generate\" or a readable file");
  Packing pk;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double x, y, z, a;
    int s;
    if (!(ls >> x >> y >> z >> a >> s) || s < 0 || s >= c.n_species() || !(a > 0))
      throw InputError("run.packing", fmt::format("\"{}\" line {}", c.run.packing, lineno),
                       fmt::format("expected 'x y z radius species' (SI, species 0..{})", c.n_species() - 1));
    pk.position.push_back({x, y, z});
    pk.radius.push_back(a);
    pk.species.push_back(s);
  }
  if (pk.position.empty()) throw InputError("run.packing", "\"" + c.run.packing + "\"", "the file holds no particles");
  return pk;
}


}  // namespace

Packing Simulation::make_packing(const Case& c) {
  if (c.run.packing != "generate") return read_packing_file(c);
  // Pack spheres inflated by their asperity (plus the packer's overlap bound), so that no pair
  // starts inside the contact range delta_rs: an initial overlap of even 1 nm gives a contact
  // force 10^3-10^4 times the drag scale and a violent start. The counts stay those of the
  // true radii (the inflated shares and phi are chosen so that they round to the same N_i).
  const PackingRequest base = packing_request(c);
  const std::vector<std::size_t> counts = species_counts(base);
  double a_min = 1e300;
  for (double a : base.radii) a_min = std::min(a_min, a);
  PackingRequest inflated = base;
  double total = 0;
  std::vector<double> vol(base.radii.size());
  for (std::size_t s = 0; s < base.radii.size(); ++s) {
    inflated.radii[s] = base.radii[s] + c.particles.asperities[s] + base.max_overlap * a_min;
    vol[s] = static_cast<double>(counts[s]) * 4.0 / 3.0 * std::numbers::pi * std::pow(inflated.radii[s], 3);
    total += vol[s];
  }
  for (std::size_t s = 0; s < base.radii.size(); ++s) inflated.volume_shares[s] = vol[s] / total;
  inflated.volume_fraction = total / (base.box.x * base.box.y * base.box.z);
  if (inflated.volume_fraction >= 0.74)
    throw InputError("particles.volume_fraction", fmt::format("{:g}", base.volume_fraction),
                     "too dense to pack with the asperities kept apart; expected phi below about 0.64");
  Packing pk = generate_packing(inflated);
  for (std::size_t i = 0; i < pk.radius.size(); ++i) pk.radius[i] = base.radii[pk.species[i]];
  pk.achieved_volume_fraction = base.volume_fraction;
  return pk;
}

Simulation::Simulation(const Case& c, const Packing& packing, const Comm& comm) : case_(c), comm_(&comm) {
  // The pair kernel's width (SLURRY_SIMD) is chosen here, outside any parallel region: a bad
  // value is an InputError before the first step, not an exception inside the pair pass's team.
  packed_pair_lanes();
  model_ = make_interaction_model(c);
  shear_rate_ = c.nominal_shear_rate();
  wall_velocity_ = c.top_wall_velocity();
  dt_ = resolve_time_step(c);
  coupling_interval_ = std::max(1, static_cast<int>(std::lround(c.fluid.time_step / dt_)));
  profile_bins_ = c.output.profile_bins > 0 ? c.output.profile_bins : c.domain.cells[2];

  box_.set_size(c.domain.size);
  box_.lees_edwards = c.lees_edwards();
  box_.le_velocity = box_.lees_edwards ? shear_rate_ * box_.L.z : 0.0;

  // Listing distances per species pair: a_r + a_s + reach_rs + skin.
  const int ns = c.n_species();
  double a_min = 1e300, max_center = 0;
  for (const auto& s : model_.species) a_min = std::min(a_min, s.radius);
  const double skin = c.particles.skin > 0 ? c.particles.skin : 0.1 * a_min;
  pair_cut2_.assign(ns * ns, 0.0);
  for (int r = 0; r < ns; ++r)
    for (int s = 0; s < ns; ++s) {
      const double cut = model_.species[r].radius + model_.species[s].radius + model_.pair[r][s].reach;
      max_center = std::max(max_center, cut);
      pair_cut2_[r * ns + s] = (cut + skin) * (cut + skin);
    }
  // Minimum image needs every periodic length above twice the listing distance.
  const int periodic_dims = box_.lees_edwards ? 3 : 2;
  for (int d = 0; d < periodic_dims; ++d)
    if (box_.L[d] < 2 * (max_center + skin))
      throw InputError(fmt::format("domain.size[{}]", d), fmt::format("{:g}", box_.L[d]),
                       fmt::format("the box is too small for the particles and their interaction range: expected at "
                                   "least {:g} m (twice the largest pair distance plus skin)",
                                   2 * (max_center + skin)));
  builder_.configure(box_, max_center, skin);
  list_.skin = skin;
  list_.cutoff = max_center + skin;
  if (comm.distributed()) {
    std::array<int, 3> bricks = c.domain.decomposition;
    if (bricks[0] == 0) bricks = Decomposition::choose(comm.size(), box_, list_.cutoff);
    if (bricks[0] * bricks[1] * bricks[2] != comm.size())
      throw InputError("domain.decomposition", fmt::format("[{}, {}, {}]", bricks[0], bricks[1], bricks[2]),
                       fmt::format("px py pz equal to the number of ranks ({}), or \"auto\"", comm.size()));
    halo_ = std::make_unique<ParticleHalo>(comm, Decomposition(bricks, box_), list_.cutoff);
  }

  // Particles from the packing, moving with the imposed flow, not rotating.
  const std::size_t n = packing.position.size();
  p_.resize(n);
  const double z0 = box_.lees_edwards ? 0.5 * box_.L.z : 0.0;
  // fluid.model = "none" (dry granular): no drag, no fluid stress, no ambient flow.
  has_fluid_ = c.fluid.model != "none";
  flow_ = PrescribedShearFlow(has_fluid_ ? shear_rate_ : 0.0, z0, c.particles.volume_fraction, c.fluid.density,
                              c.fluid.viscosity, c.fluid.gravity, c.particles.density, drag_law_from_name(c.fluid.drag));
  for (std::size_t i = 0; i < n; ++i) {
    const int s = packing.species[i];
    const Species& sp = model_.species[s];
    p_.set_position(i, packing.position[i]);
    p_.radius[i] = packing.radius[i];
    p_.species[i] = s;
    p_.id[i] = static_cast<std::int64_t>(i);
    const double m = sp.mass * std::pow(packing.radius[i] / sp.radius, 3);
    p_.inv_mass[i] = 1.0 / m;
    p_.inv_inertia[i] = 1.0 / (0.4 * m * packing.radius[i] * packing.radius[i]);
    p_.vx[i] = flow_.velocity_x(packing.position[i].z);
  }
  n_global_ = n;
  // Rebuilds judged relative to the imposed shear (advance()): on one rank, and on z-slabs of
  // ranks, whose bricks span x and y (a particle streaming along x stays in its brick and its
  // ghosts stay ghosts; x- or y-cut bricks keep the absolute test, which also bounds how far a
  // particle may stream past a brick face between rebuilds).
  streaming_rebuilds_ = shear_rate_ > 0 &&
                        (!halo_ || (halo_->decomposition().bricks()[0] == 1 && halo_->decomposition().bricks()[1] == 1));
  streaming_z_ref_ = z0;
  if (halo_) {
    // Every rank was given the whole packing: each keeps the particles of its brick.
    wrap_into_box(p_, box_);
    const Decomposition& d = halo_->decomposition();
    std::size_t w = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (d.owner(p_.position(i)) != comm.rank()) continue;
      for (auto* v : p_.double_arrays()) (*v)[w] = (*v)[i];
      p_.species[w] = p_.species[i];
      p_.id[w] = p_.id[i];
      ++w;
    }
    p_.resize(w);
  }
  resolved_ = c.fluid.model == "resolved";
  if (resolved_) {
    if (c.fluid.void_fraction_relaxation <= 1)
      std::cerr << "slurry: WARNING: fluid.void_fraction_relaxation = 1: the divided void fraction moves V_p/29 "
                   "between cells at once, and the pressure answering it gives buoyancy spikes that made "
                   "coupled runs unstable (docs/physics.md, Deviations 14)\n";
    // fluid.model = "resolved": the VANS solver on the case's grid, driven by the top wall,
    // started from the simple-shear profile; the particles start at the fluid's velocity.
    FluidParams fp;
    fp.box_size = c.domain.size;
    fp.cells = c.domain.cells;
    fp.viscosity = c.fluid.viscosity;
    fp.density = c.fluid.density;
    fp.gravity = c.fluid.gravity;
    fp.top_wall_velocity = {wall_velocity_, 0, 0};
    fp.bg_D = c.fluid.bg_D;
    fp.bg_F = c.fluid.bg_F;
    fp.partition = c.fluid.partition;
    if (halo_) fp.bricks = halo_->decomposition().bricks();      // the grid cut like the particles
    fluid_ = std::make_unique<FluidSolver>(fp, nullptr, comm);  // bricks or z-slabs on several ranks
    fluid_->initialise_simple_shear();
    CouplingParams cp;
    cp.void_fraction_relaxation = c.fluid.void_fraction_relaxation;
    coupling_ = std::make_unique<FluidParticleCoupling>(fluid_->grid(), fp, cp, comm);
  }
  rebuild_neighbors();
  if (resolved_) coupling_->to_fluid(p_, *fluid_);
  compute_forces(nullptr, nullptr);
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

double Simulation::fluid_velocity_x(double z) const {
  if (!resolved_) return flow_.velocity_x(z);
  const FluidZProfile prof = fluid_->z_profile();
  const auto& zs = prof.z;
  if (zs.empty()) return 0.0;
  // linear interpolation between layer centres, to the walls' velocities beyond them
  if (z <= zs.front()) return prof.u_x.front() * std::max(0.0, z) / zs.front();
  if (z >= zs.back())
    return prof.u_x.back() + (wall_velocity_ - prof.u_x.back()) * (z - zs.back()) / (box_.L.z - zs.back());
  std::size_t k = 1;
  while (k < zs.size() && zs[k] < z) ++k;
  const double w = (z - zs[k - 1]) / (zs[k] - zs[k - 1]);
  return (1 - w) * prof.u_x[k - 1] + w * prof.u_x[k];
}

std::vector<double> Simulation::fluid_shear_stress_profile() const {
  const FluidZProfile prof = fluid_->z_profile();
  const std::size_t nz = prof.z.size();
  std::vector<double> tau(nz, 0.0);
  const double eta = case_.fluid.viscosity;
  for (std::size_t k = 0; k < nz; ++k) {
    // du_x/dz by central differences, with the wall velocities at the walls
    const double z_lo = k == 0 ? 0.0 : prof.z[k - 1], u_lo = k == 0 ? 0.0 : prof.u_x[k - 1];
    const double z_hi = k + 1 == nz ? box_.L.z : prof.z[k + 1], u_hi = k + 1 == nz ? wall_velocity_ : prof.u_x[k + 1];
    const double phi = 1.0 - prof.void_fraction[k];
    tau[k] = eta * (1 + case_.fluid.bg_D * phi + case_.fluid.bg_F * phi * phi) * (u_hi - u_lo) / (z_hi - z_lo);
  }
  return tau;
}

double Simulation::bg_relative_viscosity() const {
  if (!has_fluid_) return 0.0;
  const double phi = case_.particles.volume_fraction;
  return 1.0 + case_.fluid.bg_D * phi + case_.fluid.bg_F * phi * phi;
}

void Simulation::rebuild_neighbors() {
  builder_.keep_histories(p_, list_);
  if (halo_) p_.drop_ghosts();
  wrap_into_box(p_, box_);
  // Distributed: particles that left the brick go to their new rank with their histories and
  // coupling rows; after the re-sort, the ghosts of the partners' particles are appended.
  if (halo_) halo_->migrate(p_, builder_.histories(), coupling_.get());
  builder_.sort_by_cell(p_, box_, order_);
  if (halo_) halo_->make_ghosts(p_);
  builder_.list_pairs(p_, list_, box_, pair_cut2_, case_.n_species());
  list_.time0 = time_;
  if (!box_.lees_edwards) wall_candidates(p_, model_, box_, list_.skin, wall_candidates_);
  if (has_fluid_ && !resolved_) flow_.update_drag_coefficients(p_, beta_);  // beta follows the new order
}

namespace {
using Clock = StepClock;
}  // namespace

// The force stages of a step. run_steps' team loop (sim/simulation_team.cpp) does the same
// stages per block of rows: a force added here must be added there too (the RunSteps tests
// compare the two to the bit for every kind of case).
void Simulation::evaluate_forces(PairTally* pair_tally, WallTally* wall_tally, double history_dt) {
  const std::size_t n = p_.owned();
  auto t = Clock::now();
  if (halo_) {
    halo_->update_ghosts(p_);  // the owners' positions and velocities of this step
    timers_.neighbors += lap(t);
  }
  AmbientShear ambient{has_fluid_ ? shear_rate_ : 0.0, case_.lubrication.frame == "flow"};
  if (resolved_ && ambient.lubrication_relative_to_flow && case_.lubrication.enabled) {
    // lubrication.frame = "flow" with the resolved fluid: the relative velocities of Eqs.
    // (15)-(16) are taken against the fluid's own velocity and rotation at each centre.
    sample_lubrication_flow();
    ambient.flow_velocity = flow_u_.data();
    ambient.flow_rotation = flow_w_.data();
  }
  timers_.integration += lap(t);
  list_.wraps_between_builds = resolved_;  // the coupling wraps centres (NeighborList::row_image)
  set_pair_forces(p_, list_, model_, box_, ambient, history_dt, buffers_, pair_tally);  // p.f, p.t = pair terms
  timers_.pairs += lap(t);
  if (!box_.lees_edwards) add_wall_forces(p_, model_, box_, wall_velocity_, ambient, history_dt, wall_candidates_, wall_tally);
  timers_.walls += lap(t);
  if (resolved_) {
    coupling_->add_to_particles(p_, *fluid_, case_.fluid.stokes_torque, false);  // drag, buoyancy (Eqs. 14, 18)
    const Vec3 g = case_.fluid.gravity;
    if (g.x != 0 || g.y != 0 || g.z != 0)
      for (std::size_t i = 0; i < n; ++i) {
        const double m = 1.0 / p_.inv_mass[i];  // weight m g; buoyancy comes from the fluid pressure
        p_.fx[i] += m * g.x;
        p_.fy[i] += m * g.y;
        p_.fz[i] += m * g.z;
      }
  } else if (has_fluid_) flow_.add_forces(p_, beta_);
  else if (case_.fluid.gravity.x != 0 || case_.fluid.gravity.y != 0 || case_.fluid.gravity.z != 0)
    for (std::size_t i = 0; i < n; ++i) {
      const double m = 1.0 / p_.inv_mass[i];
      p_.fx[i] += m * case_.fluid.gravity.x;
      p_.fy[i] += m * case_.fluid.gravity.y;
      p_.fz[i] += m * case_.fluid.gravity.z;
    }
  timers_.coupling += lap(t);
}

std::array<double, 2> Simulation::streaming_since_build(double time, double& strain_since_build) const {
  // Displacements since the build relative to the imposed shear (NeighborBuilder::
  // needs_rebuild_streaming): u = gamma-dot (z - z_ref) e_x streams x by strain (z0 - z_ref).
  strain_since_build = streaming_rebuilds_ ? shear_rate_ * (time + dt_ - list_.time0) : 0.0;
  return streaming_rebuilds_ && strain_since_build >= 0
             ? std::array<double, 2>{strain_since_build, -strain_since_build * streaming_z_ref_}
             : std::array<double, 2>{0.0, 0.0};
}

bool Simulation::needs_rebuild(const double moved2[2], double strain_since_build, const Box& box) const {
  // Either test alone keeps the list complete: rebuild only when both fail (the absolute one
  // holds longer while the particles do not yet stream, e.g. a dry bed starting at rest).
  return NeighborBuilder::needs_rebuild(moved2[1], list_, box) &&
         (!streaming_rebuilds_ || NeighborBuilder::needs_rebuild_streaming(moved2[0], strain_since_build, list_, box));
}

void Simulation::advance(PairTally* pair_tally, WallTally* wall_tally) { after_drift(drift(), pair_tally, wall_tally); }

bool Simulation::drift() {
  auto t = Clock::now();
  if (box_.lees_edwards) box_.le_offset = std::fmod(box_.le_velocity * (time_ + dt_), box_.L.x);
  double strain_since_build = 0;
  const std::array<double, 2> streaming = streaming_since_build(time_, strain_since_build);
  double moved2[2] = {0, 0};  // relative to the streaming (if used), absolute
  // The periods fold the displacements where centres are wrapped between rebuilds: only the
  // resolved coupling does (before binning); otherwise wraps happen at rebuilds alone.
  moved2[0] = kick_drift(p_, dt_, list_.x0, list_.y0, list_.z0, resolved_ ? box_.L.x : 0.0,
                         resolved_ ? box_.L.y : 0.0, streaming, &moved2[1]);
  if (halo_) comm_->max(moved2);  // every rank rebuilds when any must
  time_ += dt_;
  ++steps_;
  timers_.integration += lap(t);
  return needs_rebuild(moved2, strain_since_build, box_);
}

void Simulation::after_drift(bool rebuild, PairTally* pair_tally, WallTally* wall_tally) {
  auto t = Clock::now();
  if (rebuild) {
    rebuild_neighbors();
    timers_.neighbors += lap(t);
  } else if (has_fluid_ && !resolved_ && steps_ % coupling_interval_ == 0) {
    flow_.update_drag_coefficients(p_, beta_);
    timers_.coupling += lap(t);
  }
  if (resolved_ && steps_ % coupling_interval_ == 0) {
    // Every coupling interval: void fraction, solid velocity and drag per cell to the fluid,
    // one fluid step of dt_CFD; the particles then read the new fluid every DEM step.
    wrap_into_box(p_, box_);  // the 29 points of each particle are binned from its centre
    coupling_->to_fluid(p_, *fluid_);
    // Eq. (19): the fluid receives exactly what the particles got over the interval.
    max_exchange_residual_ = std::max(max_exchange_residual_, coupling_->exchange_residual());
    timers_.coupling += lap(t);
    fluid_->step(coupling_interval_ * dt_);
    timers_.fluid += lap(t);
  }
  evaluate_forces(pair_tally, wall_tally, dt_);
  t = Clock::now();
  half_kick(p_, dt_);
  timers_.integration += lap(t);
}

void Simulation::step() { advance(nullptr, nullptr); }

void Simulation::sample_lubrication_flow() {
  const std::size_t n = p_.size();
  flow_u_.resize(n);
  flow_w_.resize(n);
  // Rotation (1/2) curl u_e by central differences of the interpolated field over a small
  // fraction of a cell (the trilinear field's gradient inside the cell).
  const double d = 1e-2 * fluid_->grid().min_spacing();
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = p_.position(i);
    flow_u_[i] = fluid_->velocity_at(x);
    const auto du = [&](Vec3 e) { return (fluid_->velocity_at(x + d * e) - fluid_->velocity_at(x - d * e)) * (0.5 / d); };
    const Vec3 dx = du({1, 0, 0}), dy = du({0, 1, 0}), dz = du({0, 0, 1});  // d u / d x_k
    flow_w_[i] = {0.5 * (dy.z - dz.y), 0.5 * (dz.x - dx.z), 0.5 * (dx.y - dy.x)};
  }
}

std::vector<int> Simulation::contact_counts() const {
  std::vector<int> n(p_.size(), 0);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const bool own = i < p_.owned();
    for (std::uint32_t q = list_.first[i]; q < list_.first[i + 1]; ++q) {
      const std::uint32_t j = list_.partner[q];
      int zs;
      const double dist = norm(box_.minimum_image(p_.position(j) - p_.position(i), zs));
      if (dist - p_.radius[i] - p_.radius[j] < model_.pair[p_.species[i]][p_.species[j]].contact_gap) {
        ++n[i];
        ++n[j];
      }
    }
    if (!box_.lees_edwards && own) {
      const double gap = model_.wall[p_.species[i]].contact_gap;
      if (p_.z[i] - p_.radius[i] < gap) ++n[i];
      if (box_.L.z - p_.z[i] - p_.radius[i] < gap) ++n[i];
    }
  }
  n.resize(p_.owned());  // a ghost's count is its owner's to give
  return n;
}

PairTally Simulation::fresh_pair_tally() const {
  PairTally pt;
  pt.resize_bins(profile_bins_, box_.L.z / profile_bins_);
  double range = 0;  // the histogram spans the largest repulsion range
  for (const auto& row : model_.pair)
    for (const auto& k : row)
      if (k.repulsion) range = std::max(range, k.rep.h_cut);
  pt.separation_range = range;
  if (resolved_) {
    const FluidGrid& g = fluid_->grid();
    pt.resize_cells({g.nx(), g.ny(), g.nz()}, {g.h(0), g.h(1), g.h(2)});
  }
  return pt;
}

int Simulation::sample_window() const { return std::max(2, coupling_interval_ + coupling_interval_ % 2); }

void Simulation::step_tallied() {
  if (window_steps_ == 0) {
    window_pairs_ = fresh_pair_tally();
    step_pairs_ = window_pairs_;  // zero, with the window's shape
    window_walls_ = {};
    window_alternating_ = 0;
  } else {
    step_pairs_.clear();  // the pair pass adds to it: no allocation inside the window
  }
  PairTally& pt = step_pairs_;
  WallTally wt;
  advance(&pt, &wt);
  window_pairs_ += pt;
  window_walls_.force_bottom += wt.force_bottom;
  window_walls_.force_top += wt.force_top;
  window_walls_.contacts += wt.contacts;
  window_alternating_ += (window_steps_ % 2 == 0 ? 1.0 : -1.0) * pt.virial[kLubrication](2, 0);
  ++window_steps_;
}

StressSample Simulation::step_sampled() {
  step_tallied();
  PairTally pt = std::move(window_pairs_);
  WallTally wt = window_walls_;
  double alternating = window_alternating_;
  const int nw = window_steps_;
  window_steps_ = 0;
  window_pairs_ = {};
  double ke = 0;  // of the velocity fluctuations about the imposed flow
  for (std::size_t i = 0; i < p_.owned(); ++i) {
    const double ux = p_.vx[i] - flow_.velocity_x(p_.z[i]);
    ke += 0.5 / p_.inv_mass[i] * (ux * ux + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
  }
  // The window's sums over all ranks (one reduction per sample), then its mean: divided by its
  // steps (max_overlap stays the window's largest).
  if (halo_) reduce_tallies(pt, wt, ke, alternating);
  const double inv = 1.0 / nw;
  for (auto& t : pt.virial)
    for (double& v : t.v) v *= inv;
  for (double& v : pt.bin_shear) v *= inv;
  for (double& v : pt.cell_virial) v *= inv;
  pt.hbar_num *= inv;
  pt.hbar_den *= inv;
  for (double& v : pt.separation_count) v *= inv;
  for (double& v : pt.separation_force) v *= inv;
  StressSample s;
  s.time = time_;
  s.strain = strain();
  s.window_steps = nw;
  const double V = box_.L.x * box_.L.y * box_.L.z;
  s.lubrication_alternation = std::abs(alternating) * inv / V;
  for (int c = 0; c < kPairContributions; ++c)
    for (int k = 0; k < 9; ++k) s.sigma[c].v[k] = pt.virial[c].v[k] / V;
  s.fluid_shear_stress = bg_relative_viscosity() * case_.fluid.viscosity * shear_rate_;
  if (resolved_) {
    const std::vector<double> tau = fluid_shear_stress_profile();
    double sum = 0;
    for (double v : tau) sum += v;
    s.fluid_shear_stress = tau.empty() ? 0.0 : sum / static_cast<double>(tau.size());
    s.fluid_shear_layers = tau;
    s.fluid_wall_top_shear = fluid_->wall_shear_stress(0, true);
    s.fluid_wall_bottom_shear = fluid_->wall_shear_stress(0, false);
    // Eq. (47) per cell: the fluid at its last step, the phase fields of the last coupling, the
    // pair stress of this step per cell.
    const FluidGrid& g = fluid_->grid();
    std::vector<Vec3> u_e(g.owned_cells());
    for (int k = 0; k < g.nz(); ++k)
      for (int j = 0; j < g.ny(); ++j)
        for (int i = 0; i < g.nx(); ++i) u_e[g.packed_index(i, j, k)] = fluid_->cell_velocity(i, j, k);
    std::vector<double> stress(pt.cell_virial.size());
    const double vc = g.cell_volume();
    for (std::size_t k = 0; k < stress.size(); ++k) stress[k] = pt.cell_virial[k] / vc;
    ViscosityFieldInput in;
    in.nx = g.nx();
    in.ny = g.ny();
    in.nz = g.nz();
    in.h = {g.h(0), g.h(1), g.h(2)};
    in.void_fraction = coupling_->void_fraction();
    in.fluid_velocity = u_e;
    in.solid_velocity = coupling_->solid_velocity();
    in.particle_stress = stress;
    in.eta_e = case_.fluid.viscosity;
    in.bg_D = case_.fluid.bg_D;
    in.bg_F = case_.fluid.bg_F;
    in.top_wall_velocity = {wall_velocity_, 0, 0};
    s.field = viscosity_field(in);
    s.has_field = true;
  }
  const double v_bin = V / profile_bins_;
  s.bin_shear.resize(pt.bin_shear.size());
  for (std::size_t k = 0; k < pt.bin_shear.size(); ++k) s.bin_shear[k] = pt.bin_shear[k] / v_bin;
  const double area = box_.L.x * box_.L.y;
  s.wall_top_shear = wt.force_top.x * inv / area;
  s.wall_bottom_shear = -wt.force_bottom.x * inv / area;
  s.contacts_per_particle =
      n_global_ ? 2.0 * static_cast<double>(pt.contacts) * inv / static_cast<double>(n_global_) : 0.0;
  s.wall_contacts = static_cast<double>(wt.contacts) * inv;
  s.max_overlap = pt.max_overlap;
  s.hbar_num = pt.hbar_num;
  s.hbar_den = pt.hbar_den;
  s.separation_range = pt.separation_range;
  s.separation_count.assign(pt.separation_count.begin(), pt.separation_count.end());
  s.separation_force.assign(pt.separation_force.begin(), pt.separation_force.end());
  s.kinetic_energy = ke;
  return s;
}

// The sums of every rank's pairs (each tallied once, by the rank owning its listing particle),
// walls and particles, in one reduction; the largest overlap in a second.
void Simulation::reduce_tallies(PairTally& pt, WallTally& wt, double& ke, double& alternating) const {
  std::vector<double> buf;
  buf.reserve(40 + 2 * PairTally::kSeparationBins + pt.bin_shear.size() + pt.cell_virial.size());
  for (const Tensor3& t : pt.virial) buf.insert(buf.end(), t.v.begin(), t.v.end());
  buf.insert(buf.end(), {static_cast<double>(pt.contacts), pt.hbar_num, pt.hbar_den, wt.force_bottom.x, wt.force_bottom.y,
                         wt.force_bottom.z, wt.force_top.x, wt.force_top.y, wt.force_top.z,
                         static_cast<double>(wt.contacts), ke, alternating});
  buf.insert(buf.end(), pt.separation_count.begin(), pt.separation_count.end());
  buf.insert(buf.end(), pt.separation_force.begin(), pt.separation_force.end());
  buf.insert(buf.end(), pt.bin_shear.begin(), pt.bin_shear.end());
  buf.insert(buf.end(), pt.cell_virial.begin(), pt.cell_virial.end());
  comm_->sum(buf);
  std::size_t at = 0;
  for (Tensor3& t : pt.virial)
    for (double& v : t.v) v = buf[at++];
  pt.contacts = std::lround(buf[at++]);
  pt.hbar_num = buf[at++];
  pt.hbar_den = buf[at++];
  wt.force_bottom = {buf[at], buf[at + 1], buf[at + 2]};
  wt.force_top = {buf[at + 3], buf[at + 4], buf[at + 5]};
  at += 6;
  wt.contacts = std::lround(buf[at++]);
  ke = buf[at++];
  alternating = buf[at++];
  for (double& v : pt.separation_count) v = buf[at++];
  for (double& v : pt.separation_force) v = buf[at++];
  for (double& v : pt.bin_shear) v = buf[at++];
  for (double& v : pt.cell_virial) v = buf[at++];
  pt.max_overlap = comm_->max(pt.max_overlap);
}

}  // namespace slurry
