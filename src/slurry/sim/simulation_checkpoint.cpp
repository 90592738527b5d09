#include "slurry/sim/simulation_checkpoint.hpp"

#include <fmt/format.h>

#include <array>
#include <limits>

#include <algorithm>
#include <optional>
#include <unordered_map>

#include "slurry/core/error.hpp"
#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/domain/decomposition.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/neighbors/particle_halo.hpp"
#include "slurry/particles/integrator.hpp"

namespace slurry {

struct GatheredSimulation {
  ParticleSet particles;
  NeighborList list;
  std::vector<double> beta;
  std::optional<FluidParticleCoupling> coupling;  // the rows of every particle, in `particles`' order
  std::unique_ptr<FluidSolver> fluid;  // the whole fluid state, when the ranks hold slabs of it
};

void GatheredSimulationDeleter::operator()(GatheredSimulation* g) const { delete g; }

// The private state of the classes that declare it a friend, listed once for both directions.
struct CheckpointAccess {
  template <class Ar>
  static void vec3(Ar& ar, const std::string& name, Vec3& v) {
    std::vector<Vec3> one{v};
    ar.array(name, one);
    if (one.size() != 1) throw Hdf5Error(fmt::format("{}/{} is not one vector", ar.current_group(), name));
    v = one[0];
  }

  template <class Ar>
  static void face_vector(Ar& ar, const std::string& name, std::array<std::vector<double>, 3>& v) {
    ar.array(name + "_x", v[0]);
    ar.array(name + "_y", v[1]);
    ar.array(name + "_z", v[2]);
  }

  // Per-particle vectors held one array per component, stored as one (n, 3) dataset as before.
  template <class Ar>
  static void rows3(Ar& ar, const std::string& name, std::array<ParticleArray, 3>& v) {
    std::vector<Vec3> rows(v[0].size());
    if constexpr (Ar::writing)
      for (std::size_t r = 0; r < rows.size(); ++r) rows[r] = {v[0][r], v[1][r], v[2][r]};
    ar.array(name, rows);
    if constexpr (!Ar::writing) {
      for (ParticleArray& c : v) c.resize(rows.size());
      for (std::size_t r = 0; r < rows.size(); ++r) {
        v[0][r] = rows[r].x;
        v[1][r] = rows[r].y;
        v[2][r] = rows[r].z;
      }
    }
  }

  template <class Ar>
  static void particles(Ar& ar, ParticleSet& p) {
    static constexpr std::array<const char*, 24> names = {
        "x",  "y",  "z",  "vx", "vy", "vz", "wx",     "wy",       "wz",          "fx",   "fy",   "fz",
        "tx", "ty", "tz", "radius", "inv_mass", "inv_inertia", "wb_x", "wb_y", "wb_z", "wt_x", "wt_y", "wt_z"};
    auto arrays = p.double_arrays();
    static_assert(std::tuple_size_v<decltype(arrays)> == names.size(),
                  "ParticleSet::double_arrays() changed: name the new array here");
    for (std::size_t k = 0; k < names.size(); ++k) ar.array(names[k], *arrays[k]);
    ar.array("species", p.species);
    ar.array("id", p.id);
  }

  template <class Ar>
  static void neighbors(Ar& ar, NeighborList& l) {
    ar.array("first", l.first);
    ar.array("partner", l.partner);
    ar.array("shear_x", l.shear_x);
    ar.array("shear_y", l.shear_y);
    ar.array("shear_z", l.shear_z);
    ar.array("touching", l.touching);
    ar.array("x0", l.x0);
    ar.array("y0", l.y0);
    ar.array("z0", l.z0);
    ar.value("le_offset0", l.le_offset0);
    // The build time (for the streaming rebuild test); a checkpoint written before it was kept
    // has none: NaN, and the absolute test alone decides until the next build.
    if constexpr (Ar::writing) {
      ar.array("time0", std::vector<double>{l.time0});
    } else {
      std::vector<double> t0;
      if (ar.has("time0")) ar.array("time0", t0);
      l.time0 = t0.size() == 1 ? t0[0] : std::numeric_limits<double>::quiet_NaN();
    }
    ar.value("skin", l.skin);
    ar.value("cutoff", l.cutoff);
    ar.value("builds", l.builds);
    l.reach2.clear();  // derived from the pairs and the model: the next pair pass refills it
  }

  template <class Ar>
  static void krylov(Ar& ar, KrylovWork& w) {
    ar.array("r", w.r);
    ar.array("z", w.z);
    ar.array("p", w.p);
    ar.array("q", w.q);
  }

  template <class Ar>
  static void fluid(Ar& ar, FluidSolver& s) {
    FluidFields& f = s.f_;
    ar.array("void_fraction", f.void_fraction);
    ar.array("void_fraction_old", f.void_fraction_old);
    ar.array("pressure", f.pressure);
    ar.array("drag_coefficient", f.drag_coefficient);
    face_vector(ar, "solid_velocity", f.solid_velocity);
    face_vector(ar, "body_force", f.body_force);
    face_vector(ar, "velocity", f.velocity);
    ar.value("phase_set", s.phase_set_);
    ar.value("time", s.time_);
    ar.value("steps", s.steps_);
    ar.value("mass_residual", s.stats_.mass_residual);
    ar.value("volume_change_rate", s.stats_.volume_change_rate);
    ar.group("work", [&] {
      ar.array("eta_extra", s.eta_extra_);
      ar.array("mu_eff", s.mu_eff_);
      face_vector(ar, "eps_face", s.eps_face_);
      face_vector(ar, "eps_face_old", s.eps_face_old_);
      face_vector(ar, "drag_face", s.drag_face_);
      face_vector(ar, "solid_face", s.solid_face_);
      face_vector(ar, "force_face", s.force_face_);
      face_vector(ar, "a", s.a_);
      face_vector(ar, "mixture", s.mixture_);
      face_vector(ar, "mass_flux", s.mass_flux_);
      face_vector(ar, "predicted", s.predicted_);
      face_vector(ar, "rhs", s.rhs_);
      face_vector(ar, "explicit", s.explicit_);
      face_vector(ar, "scratch", s.scratch_);
      face_vector(ar, "inv_diag", s.inv_diag_);
      face_vector(ar, "coeff", s.coeff_);
      ar.array("divergence", s.divergence_);
      ar.array("dp", s.dp_);
      // The momentum CG's work arrays carry nothing from one step to the next (cg_start sets them):
      // the first component's, as the file has always held one set.
      ar.group("krylov", [&] { krylov(ar, s.work_[0]); });
    });
  }

  template <class Ar>
  static void shares(Ar& ar, ParticleCellShares& s) {
    ar.array("offset", s.offset);
    std::vector<std::uint32_t> cell(s.share.size());
    std::vector<double> fraction(s.share.size());
    for (std::size_t k = 0; k < s.share.size(); ++k) {
      cell[k] = s.share[k].cell;
      fraction[k] = s.share[k].fraction();  // the file keeps the fraction (a multiple of 1/29)
    }
    ar.array("cell", cell);
    ar.array("fraction", fraction);
    if constexpr (!Ar::writing) {
      if (cell.size() != fraction.size() || (!s.offset.empty() && s.offset.back() != cell.size()))
        throw Hdf5Error(fmt::format("{}: the cell shares do not fit together", ar.current_group()));
      s.share.resize(cell.size());
      for (std::size_t k = 0; k < cell.size(); ++k) {
        const int points = divided_points_of(fraction[k]);
        if (points < 1)
          throw Hdf5Error(fmt::format("{}: cell share fraction[{}] = {:.17g}: a multiple of 1/{} in (0, 1] expected",
                                      ar.current_group(), k, fraction[k], kDividedPoints));
        s.share[k] = {cell[k], static_cast<std::uint32_t>(points)};
      }
      if (const std::string why = share_rows_problem(s); !why.empty())
        throw Hdf5Error(fmt::format("{}: the cell share rows: {}", ar.current_group(), why));
    }
  }

  template <class Ar>
  static void coupling(Ar& ar, FluidParticleCoupling& c) {
    ar.array("eps_filtered", c.eps_filtered_);
    ar.group("shares", [&] { shares(ar, c.shares_); });
    ar.group("shares_previous", [&] { shares(ar, c.shares_previous_); });
    ar.array("solid_volume", c.solid_volume_);
    ar.array("eps", c.eps_);
    ar.array("n_beta", c.n_beta_);
    ar.array("u_p", c.u_p_);
    ar.array("body_force", c.body_force_);
    ar.array("drag_sum_cell", c.drag_sum_cell_);
    ar.value("clamped", c.clamped_);
    ar.array("ids", c.ids_);
    ar.array("beta", c.beta_);
    rows3(ar, "drag_accumulated", c.drag_sum_);
    rows3(ar, "buoyancy", c.buoyancy_);
    ar.array("omega_fluid", c.omega_fluid_);
    rows3(ar, "fluid_velocity", c.fluid_velocity_);
    ar.value("steps_accumulated", c.steps_accumulated_);
    ar.value("ready", c.ready_);
    ar.value("sampled", c.sampled_);
    ar.value("rotation_sampled", c.rotation_sampled_);
    ar.value("sampled_fluid_step", c.sampled_fluid_step_);
    ar.value("sampled_fluid_time", c.sampled_fluid_time_);
    ar.group("exchange", [&] {
      vec3(ar, "particle_drag", c.exchange_.particle_drag);
      vec3(ar, "fluid_drag", c.exchange_.fluid_drag);
      ar.value("to_walls_z", c.exchange_.to_walls_z);
      ar.value("steps", c.exchange_.steps);
    });
    vec3(ar, "buoyancy_total", c.buoyancy_total_);
    vec3(ar, "torque_total", c.torque_total_);
    ar.array("div_stress", c.div_stress_);
    ar.array("beta_table", c.beta_table_);
  }

  template <class Ar>
  static void simulation(Ar& ar, Simulation& s) {
    ar.value("time", s.time_);
    ar.value("steps", s.steps_);
    ar.value("le_offset", s.box_.le_offset);
    ar.value("resolved", s.resolved_);
    ar.group("particles", [&] { particles(ar, s.p_); });
    ar.group("neighbors", [&] { neighbors(ar, s.list_); });
    ar.array("order", s.order_);
    ar.array("wall_candidates", s.wall_candidates_);
    ar.array("beta", s.beta_);
    if (s.resolved_) {
      if constexpr (!Ar::writing) {
        if (s.fluid_->partitioned()) {  // the one-rank layout read whole, this rank's slab kept
          const std::unique_ptr<FluidSolver> whole = std::make_unique<FluidSolver>(s.fluid_->params());
          ar.group("fluid", [&] { fluid(ar, *whole); });
          s.fluid_->adopt_whole(*whole);
        } else {
          ar.group("fluid", [&] { fluid(ar, *s.fluid_); });
        }
      } else {
        ar.group("fluid", [&] { fluid(ar, *s.fluid_); });
      }
      ar.group("coupling", [&] { coupling(ar, *s.coupling_); });
    }
  }

  template <class Ar>
  static void profile(Ar& ar, SolidProfile& p) {
    ar.value("bins", p.bins_);
    ar.value("Lz", p.Lz_);
    ar.value("area", p.area_);
    ar.array("volume", p.vol_);
    ar.array("momentum", p.mom_);
    ar.array("stress", p.stress_);
    ar.value("samples", p.samples_);
    ar.value("stress_samples", p.stress_samples_);
    if constexpr (!Ar::writing)
      if (p.bins_ < 0 || p.vol_.size() != static_cast<std::size_t>(p.bins_) || p.mom_.size() != p.vol_.size())
        throw Hdf5Error(fmt::format("{}: the profile sums do not fit together", ar.current_group()));
  }

  // Collective: every rank's owned particles (with beta), the touching pairs listed under them
  // (each pair once) and their coupling rows, to rank 0, sorted by id there.
  static GatheredSimulationPtr gather(const Simulation& s) {
    const Comm& comm = *s.comm_;
    const ParticleSet& p = s.p_;
    const std::size_t n = p.owned();
    constexpr std::size_t kRow = 27;  // 24 arrays, species, id, beta
    const bool has_beta = !s.beta_.empty();
    std::vector<double> mine;
    mine.reserve(kRow * n);
    ParticleSet& pm = const_cast<ParticleSet&>(p);
    for (std::size_t i = 0; i < n; ++i) {
      for (auto* v : pm.double_arrays()) mine.push_back((*v)[i]);
      mine.push_back(static_cast<double>(p.species[i]));
      mine.push_back(static_cast<double>(p.id[i]));
      mine.push_back(has_beta && i < s.beta_.size() ? s.beta_[i] : 0.0);
    }
    std::vector<double> hist;
    const NeighborList& l = s.list_;
    for (std::size_t i = 0; i < n && i + 1 < l.first.size(); ++i)
      for (std::uint32_t q = l.first[i]; q < l.first[i + 1]; ++q)
        if (l.touching[q])
          hist.insert(hist.end(), {static_cast<double>(p.id[i]), static_cast<double>(p.id[l.partner[q]]), l.shear_x[q],
                                   l.shear_y[q], l.shear_z[q]});
    std::vector<double> rows;
    if (s.coupling_) {
      FluidParticleCoupling copy = *s.coupling_;
      const std::vector<std::int64_t> ids = copy.ids_;
      copy.pack_and_drop(ids, rows);
    }
    const std::vector<double> all = comm.gather(mine, 0), all_hist = comm.gather(hist, 0), all_rows = comm.gather(rows, 0);
    std::unique_ptr<FluidSolver> whole_fluid = s.fluid_ ? s.fluid_->gather_whole() : nullptr;
    if (!comm.root()) return nullptr;

    GatheredSimulationPtr g(new GatheredSimulation);
    g->fluid = std::move(whole_fluid);
    const std::size_t total = all.size() / kRow;
    std::vector<std::size_t> by_id(total);
    for (std::size_t k = 0; k < total; ++k) by_id[k] = k;
    std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return all[kRow * a + 25] < all[kRow * b + 25]; });
    ParticleSet& w = g->particles;
    w.resize(total);
    if (has_beta) g->beta.resize(total);
    std::unordered_map<std::int64_t, std::uint32_t> index;
    for (std::size_t q = 0; q < total; ++q) {
      const double* r = &all[kRow * by_id[q]];
      std::size_t at = 0;
      for (auto* v : w.double_arrays()) (*v)[q] = r[at++];
      w.species[q] = static_cast<int>(r[at++]);
      w.id[q] = static_cast<std::int64_t>(r[at++]);
      if (has_beta) g->beta[q] = r[at];
      index[w.id[q]] = static_cast<std::uint32_t>(q);
    }
    // The pair list: the touching pairs only, under the lower id as always.
    NeighborList& nl = g->list;
    nl.first.assign(total + 1, 0);
    std::vector<std::array<double, 5>> h;
    for (std::size_t k = 0; k + 4 < all_hist.size(); k += 5)
      h.push_back({all_hist[k], all_hist[k + 1], all_hist[k + 2], all_hist[k + 3], all_hist[k + 4]});
    std::sort(h.begin(), h.end(), [&](const auto& a, const auto& b) {
      return index.at(static_cast<std::int64_t>(a[0])) < index.at(static_cast<std::int64_t>(b[0]));
    });
    for (const auto& e : h) {
      ++nl.first[index.at(static_cast<std::int64_t>(e[0])) + 1];
      nl.partner.push_back(index.at(static_cast<std::int64_t>(e[1])));
      nl.shear_x.push_back(e[2]);
      nl.shear_y.push_back(e[3]);
      nl.shear_z.push_back(e[4]);
      nl.touching.push_back(1);
    }
    for (std::size_t i = 0; i < total; ++i) nl.first[i + 1] += nl.first[i];
    nl.x0 = w.x;
    nl.y0 = w.y;
    nl.z0 = w.z;
    nl.le_offset0 = l.le_offset0;
    nl.time0 = s.time_;  // x0 are the current positions (a reader of a gathered file rebuilds)
    nl.skin = l.skin;
    nl.cutoff = l.cutoff;
    nl.builds = l.builds;
    nl.reach2.clear();
    if (s.coupling_) {
      g->coupling.emplace(*s.coupling_);
      FluidParticleCoupling& c = *g->coupling;
      std::vector<double> scratch;
      const std::vector<std::int64_t> own = c.ids_;
      c.pack_and_drop(own, scratch);
      c.unpack(all_rows);
      c.follow_ids(w);  // the rows in the order of the sorted particles
    }
    return g;
  }

  static void save(CheckpointWriter& w, Simulation& s, GatheredSimulation* g) {
    if (!g) {
      simulation(w, s);
      return;
    }
    // The gathered state in place of rank 0's own while it is written.
    std::vector<std::uint32_t> no_order, no_walls;
    const auto exchange = [&] {  // swaps the gathered state in, and (called again) back out
      std::swap(s.p_, g->particles);
      std::swap(s.list_, g->list);
      std::swap(s.beta_, g->beta);
      std::swap(s.order_, no_order);
      std::swap(s.wall_candidates_, no_walls);
      if (g->coupling) std::swap(*s.coupling_, *g->coupling);
      if (g->fluid) std::swap(s.fluid_, g->fluid);
    };
    exchange();
    try {
      simulation(w, s);
    } catch (...) {
      exchange();
      throw;
    }
    exchange();
  }

  // After restoring a whole (one-rank layout) state: keep this rank's particles and their
  // coupling rows, and rebuild the pair list (with the restored histories) and the halo, as a
  // neighbour rebuild does. On one rank it only rebuilds.
  static void redistribute(Simulation& s) {
    ParticleSet& p = s.p_;
    s.builder_.keep_histories(p, s.list_);
    wrap_into_box(p, s.box_);
    if (s.halo_) {
      const Decomposition& d = s.halo_->decomposition();
      const int me = s.comm_->rank();
      std::vector<std::int64_t> elsewhere;
      std::size_t w = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (d.owner(p.position(i)) != me) {
          elsewhere.push_back(p.id[i]);
          continue;
        }
        for (auto* v : p.double_arrays()) (*v)[w] = (*v)[i];
        p.species[w] = p.species[i];
        p.id[w] = p.id[i];
        ++w;
      }
      p.resize(w);
      if (s.coupling_) {
        std::vector<double> scratch;
        s.coupling_->pack_and_drop(elsewhere, scratch);
      }
    }
    s.builder_.sort_by_cell(p, s.box_, s.order_);
    if (s.halo_) s.halo_->make_ghosts(p);
    s.builder_.list_pairs(p, s.list_, s.box_, s.pair_cut2_, s.case_.n_species());
    s.list_.time0 = s.time_;
    s.wall_candidates_.clear();
    if (!s.box_.lees_edwards) wall_candidates(p, s.model_, s.box_, s.list_.skin, s.wall_candidates_);
    if (s.has_fluid_ && !s.resolved_) s.flow_.update_drag_coefficients(p, s.beta_);
  }

  static void keep_sums(SolidProfile& prof, bool root) {
    if (root) return;
    std::fill(prof.vol_.begin(), prof.vol_.end(), 0.0);
    std::fill(prof.mom_.begin(), prof.mom_.end(), 0.0);
  }

  static void check(Simulation& s, std::size_t n_expected) {
    auto bad = [](const std::string& what, std::size_t got, std::size_t want) {
      throw InputError("--restart", "the checkpoint",
                       fmt::format("does not fit this case: {} has {} entries, expected {}", what, got, want));
    };
    const std::size_t n = s.p_.size();
    if (n != n_expected) bad("/simulation/particles", n, n_expected);
    for (auto* v : s.p_.double_arrays())
      if (v->size() != n) bad("a particle array", v->size(), n);
    if (s.p_.species.size() != n) bad("particles/species", s.p_.species.size(), n);
    if (s.p_.id.size() != n) bad("particles/id", s.p_.id.size(), n);
    const NeighborList& l = s.list_;
    if (l.first.size() != n + 1) bad("neighbors/first", l.first.size(), n + 1);
    if (l.first.back() != l.partner.size()) bad("neighbors/partner", l.partner.size(), l.first.back());
    for (const auto* v : {&l.shear_x, &l.shear_y, &l.shear_z})
      if (v->size() != l.partner.size()) bad("neighbors/shear", v->size(), l.partner.size());
    if (l.touching.size() != l.partner.size()) bad("neighbors/touching", l.touching.size(), l.partner.size());
    for (const auto* v : {&l.x0, &l.y0, &l.z0})
      if (v->size() != n) bad("neighbors/x0", v->size(), n);
    for (std::size_t i = 0; i < n; ++i)
      if (l.first[i] > l.first[i + 1]) bad("neighbors/first (not ascending)", i, n);
    for (std::uint32_t j : l.partner)
      if (j >= n) bad("neighbors/partner (index out of range)", j, n);
    for (std::uint32_t j : s.wall_candidates_)
      if (j >= n) bad("wall_candidates (index out of range)", j, n);
    for (int sp : s.p_.species)
      if (sp < 0 || sp >= s.case_.n_species()) bad("particles/species (species out of range)", static_cast<std::size_t>(sp), static_cast<std::size_t>(s.case_.n_species()));
    if (!s.beta_.empty() && s.beta_.size() != n) bad("beta", s.beta_.size(), n);
    if (s.resolved_) {
      const std::size_t cells = s.fluid_->grid().storage_size();
      const FluidFields& f = s.fluid_->fields();
      for (const auto* v : {&f.void_fraction, &f.void_fraction_old, &f.pressure, &f.drag_coefficient, &f.velocity[0],
                            &f.velocity[1], &f.velocity[2]})
        if (v->size() != cells) bad("/simulation/fluid", v->size(), cells);
      const FluidParticleCoupling& c = *s.coupling_;
      if (c.shares_.particles() != n && !c.shares_.share.empty()) bad("coupling/shares", c.shares_.particles(), n);
      if (c.eps_.size() != s.fluid_->grid().owned_cells()) bad("coupling/eps", c.eps_.size(), s.fluid_->grid().owned_cells());
      for (const auto& sh : c.shares_.share)
        if (sh.cell >= c.eps_.size()) bad("coupling/shares (cell out of range)", sh.cell, c.eps_.size());
    }
  }
};

void checkpoint_io(CheckpointWriter& w, SolidProfile& profile) { CheckpointAccess::profile(w, profile); }
void checkpoint_io(CheckpointReader& r, SolidProfile& profile) { CheckpointAccess::profile(r, profile); }

GatheredSimulationPtr gather_simulation(const Simulation& sim) { return CheckpointAccess::gather(sim); }

void keep_profile_sums_on_root(SolidProfile& profile, bool root) { CheckpointAccess::keep_sums(profile, root); }

void save_simulation(CheckpointWriter& w, const Simulation& sim, const GatheredSimulation* whole) {
  // The visitor takes non-const references for both directions; the writer only reads them
  // (and puts back what it swapped in).
  w.group("simulation", [&] {
    CheckpointAccess::save(w, const_cast<Simulation&>(sim), const_cast<GatheredSimulation*>(whole));
  });
}

Packing checkpoint_packing(const CheckpointReader& r) {
  Packing pk;
  const Hdf5File& f = r.file();
  try {
    const auto x = f.read<double>("/simulation/particles/x"), y = f.read<double>("/simulation/particles/y"),
               z = f.read<double>("/simulation/particles/z"), a = f.read<double>("/simulation/particles/radius");
    const auto s = f.read<std::int32_t>("/simulation/particles/species");
    if (y.size() != x.size() || z.size() != x.size() || a.size() != x.size() || s.size() != x.size())
      throw Hdf5Error("/simulation/particles: the arrays differ in length");
    for (std::size_t i = 0; i < x.size(); ++i) {
      pk.position.push_back({x[i], y[i], z[i]});
      pk.radius.push_back(a[i]);
      pk.species.push_back(s[i]);
    }
  } catch (const Hdf5Error& e) {
    throw InputError("--restart", "the checkpoint", std::string("damaged: ") + e.what());
  }
  pk.achieved_volume_fraction = 0;
  pk.max_overlap = 0;
  return pk;
}

void restore_simulation(CheckpointReader& r, Simulation& sim) {
  const std::size_t n = sim.global_particles();
  const int written_by =
      r.file().has_attribute("/", "ranks") ? r.file().attribute<std::int32_t>("/", "ranks") : 1;
  sim.particles().ghosts = 0;  // the checkpoint holds every particle, no ghosts
  try {
    bool resolved = false;
    r.group("simulation", [&] { r.value("resolved", resolved); });
    if (resolved != sim.resolved())
      throw InputError("--restart", resolved ? "a resolved-fluid checkpoint" : "a checkpoint without resolved fluid",
                       fmt::format("does not fit this case (fluid.model = \"{}\")", sim.config().fluid.model));
    r.group("simulation", [&] { CheckpointAccess::simulation(r, sim); });
  } catch (const Hdf5Error& e) {
    throw InputError("--restart", "the checkpoint", std::string("damaged: ") + e.what());
  }
  CheckpointAccess::check(sim, n);
  if (written_by > 1 || sim.comm().distributed()) CheckpointAccess::redistribute(sim);
}

}  // namespace slurry
