#include "slurry/sim/simulation_checkpoint.hpp"

#include <fmt/format.h>

#include <array>

#include "slurry/core/error.hpp"
#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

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
    ar.value("skin", l.skin);
    ar.value("cutoff", l.cutoff);
    ar.value("builds", l.builds);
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
      ar.group("krylov", [&] { krylov(ar, s.work_); });
    });
  }

  template <class Ar>
  static void shares(Ar& ar, ParticleCellShares& s) {
    ar.array("offset", s.offset);
    std::vector<std::uint32_t> cell(s.share.size());
    std::vector<double> fraction(s.share.size());
    for (std::size_t k = 0; k < s.share.size(); ++k) {
      cell[k] = s.share[k].cell;
      fraction[k] = s.share[k].fraction;
    }
    ar.array("cell", cell);
    ar.array("fraction", fraction);
    if constexpr (!Ar::writing) {
      if (cell.size() != fraction.size() || (!s.offset.empty() && s.offset.back() != cell.size()))
        throw Hdf5Error(fmt::format("{}: the cell shares do not fit together", ar.current_group()));
      s.share.resize(cell.size());
      for (std::size_t k = 0; k < cell.size(); ++k) s.share[k] = {cell[k], fraction[k]};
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
    ar.array("drag_accumulated", c.drag_accumulated_);
    ar.array("buoyancy", c.buoyancy_);
    ar.array("omega_fluid", c.omega_fluid_);
    ar.array("fluid_velocity", c.fluid_velocity_);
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
      ar.group("fluid", [&] { fluid(ar, *s.fluid_); });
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
      const FluidFields& f = s.fluid_->f_;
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

void save_simulation(CheckpointWriter& w, const Simulation& sim) {
  // The visitor takes non-const references for both directions; the writer only reads them.
  w.group("simulation", [&] { CheckpointAccess::simulation(w, const_cast<Simulation&>(sim)); });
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
  const std::size_t n = sim.particles().size();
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
}

}  // namespace slurry
