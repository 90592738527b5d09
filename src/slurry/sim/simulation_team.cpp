// Simulation::run_steps: many DEM steps in one OpenMP parallel region.
//
// Why: a step of the granular bench (4,000 particles) takes some 40 us on two threads, and each
// OpenMP fork/join costs 2.7 us and each barrier 1.4 us on this machine (libgomp wakes its
// threads with a system call; core/team_barrier.hpp). With a region per pass (kick-drift, pairs,
// half kick) and the pair pass's barriers that was a quarter of the step. Here the team stays
// up for many steps and meets at two spinning barriers per step:
//   1. after the kick-drift: every thread's largest displacement is known, and every thread
//      takes the same rebuild decision from them (a maximum, exact in any order); on several
//      ranks the master thread first reduces it over the ranks and updates the ghosts, behind
//      one more barrier (MPI_THREAD_FUNNELED);
//   2. inside the pair pass (set_pair_forces_in_team): every thread's shares of partners in
//      other threads' blocks are written.
// Each thread owns the pair pass's block of rows (ForceBuffers::row_begin) for the whole step:
// it completes its particles' forces (pair terms, the other threads' shares, walls, drag), kicks
// them, drifts them in the next step. No other thread writes them, and the partner positions and
// velocities that other threads read change only after barrier 2 of the step that read them.
// The result is the trajectory of step() with a team of the same size, to the bit: the same
// blocks, the same sums in the same order per particle (tests/unit/test_threads.cpp; on several
// ranks tests/mpi/mpi_consistency.cpp).
//
// A step that needs a new neighbour list, or couples to the resolved fluid, leaves the region
// after its drift; after_drift() rebuilds (or runs to_fluid and the fluid step) and finishes it
// with the per-pass regions, and the next region starts.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "slurry/core/parallel.hpp"
#include "slurry/core/team_barrier.hpp"
#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/neighbors/particle_halo.hpp"
#include "slurry/particles/integrator.hpp"
#include "slurry/sim/simulation.hpp"
#include "slurry/sim/step_clock.hpp"

namespace slurry {

namespace {
using Clock = StepClock;
}  // namespace

// One thread (one asked for, or fewer particles than kParallelThreshold, where step() does not
// split either) runs the same loop with no barriers over all rows: it still saves a pass per
// step (the closing half kick fused into the next drift).
// The resolved fluid: the steps between couplings, once add_to_particles has sampled the fluid
// (FluidParticleCoupling::drag_rows_ready); each coupling step leaves the region after its drift
// (to_fluid and the fluid step run outside). Not with lubrication.frame = "flow" there (it samples
// the fluid at every particle every step).
bool Simulation::team_steps_apply() const {
  if (team_refused_ || omp_in_parallel()) return false;
  if (!resolved_) return true;
  if (case_.lubrication.enabled && case_.lubrication.frame == "flow") return false;
  return coupling_->drag_rows_ready(p_, *fluid_, case_.fluid.stokes_torque);
}

// The pair pass's team in step() (its region's `if` counts the rows, ghosts included): the same
// split, so the same sums.
int Simulation::team_size() const { return p_.size() >= kParallelThreshold ? omp_get_max_threads() : 1; }

void Simulation::run_steps(long k) {
  long done = 0;
  while (done < k) {
    if (!team_steps_apply()) {
      step();
      ++done;
      continue;
    }
    bool stopped = false, rebuild = false;
    done += team_steps(k - done, stopped, rebuild);
    if (stopped) {  // the region stopped after this step's drift: a rebuild or a coupling is due
      after_drift(rebuild, nullptr, nullptr);
      ++done;
    }
  }
}

long Simulation::team_steps(long k, bool& stopped, bool& rebuild) {
  stopped = rebuild = false;
  if (k <= 0) return 0;
  const int team = team_size();
  list_.wraps_between_builds = resolved_;  // as evaluate_forces (NeighborList::row_image)
  prepare_team_pair_forces(p_, list_, model_, box_, buffers_, team);
  constexpr int kPad = 8;  // one cache line per thread's maxima
  double global_moved2[2] = {0, 0};  // several ranks: the maxima over all ranks (the master's)
  std::vector<double> maxima(static_cast<std::size_t>(team) * kPad, 0.0);
  TeamBarrier barrier;
  const AmbientShear ambient{has_fluid_ ? shear_rate_ : 0.0, case_.lubrication.frame == "flow"};
  const Vec3 g = case_.fluid.gravity;
  // m g: without fluid, and with the resolved fluid (its buoyancy comes from the pressure), as
  // evaluate_forces; the prescribed flow adds the net weight in add_forces_rows.
  const bool weight = (!has_fluid_ || resolved_) && (g.x != 0 || g.y != 0 || g.z != 0);
  const bool stokes_torque = case_.fluid.stokes_torque;
  const double fold_x = resolved_ ? box_.L.x : 0.0, fold_y = resolved_ ? box_.L.y : 0.0;  // as drift()
  long done = 0;
  bool stop = false, stop_rebuild = false, refused = false;
  StepTimers lapped;
  double time_end = time_, le_offset_end = box_.le_offset;
  std::int64_t steps_end = steps_;

#pragma omp parallel num_threads(team)
  {
    const int t = omp_get_thread_num();
    const bool master = t == 0;
    if (omp_get_num_threads() != team) {  // the same answer in every thread: all skip
      if (master) refused = true;
    } else {
      // This thread's block of the pair pass's rows; of them, the owned particles are the ones it
      // kicks, drifts and gives their walls and drag (ghosts, appended after the owned ones on
      // several ranks, follow their owners).
      const std::size_t owned = p_.owned();
      const std::size_t lo = team == 1 ? 0 : std::min(owned, buffers_.row_begin[t]);
      const std::size_t hi = team == 1 ? owned : std::min(owned, buffers_.row_begin[t + 1]);
      Box box = box_;  // per thread: its Lees-Edwards offset advances with its own copy of the time
      double time = time_;
      std::int64_t steps = steps_;
      auto clock = Clock::now();
      bool stop_here = false;
      for (long s = 0; s < k; ++s) {
        // --- drift (as Simulation::drift) ---
        if (box.lees_edwards) box.le_offset = std::fmod(box.le_velocity * (time + dt_), box.L.x);
        double strain_since_build = 0;
        const std::array<double, 2> streaming = streaming_since_build(time, strain_since_build);
        double* mine = &maxima[static_cast<std::size_t>(t) * kPad];
        mine[0] = mine[1] = 0.0;
        // From the second step on, the previous step's closing half kick is done in this pass.
        kick_drift_range(p_, dt_, list_.x0, list_.y0, list_.z0, fold_x, fold_y, streaming, s > 0, lo, hi, mine[0],
                         mine[1]);
        barrier.arrive_and_wait(team);  // 1: every block's displacements
        double moved2[2] = {0, 0};
        for (int u = 0; u < team; ++u) {
          moved2[0] = std::max(moved2[0], maxima[static_cast<std::size_t>(u) * kPad]);
          moved2[1] = std::max(moved2[1], maxima[static_cast<std::size_t>(u) * kPad + 1]);
        }
        time += dt_;
        ++steps;
        if (master) lapped.integration += lap(clock);
        const bool coupling_step = resolved_ && steps % coupling_interval_ == 0;
        if (halo_) {
          // Several ranks (MPI_THREAD_FUNNELED: the master thread calls MPI): every rank rebuilds
          // when any must (as drift), and, if the step goes on here, the ghosts take their
          // owners' new positions and velocities (as evaluate_forces) before any thread reads a
          // partner. (A step that stops has its ghosts updated outside, by after_drift.)
          if (master) {
            comm_->max(moved2);
            global_moved2[0] = moved2[0];
            global_moved2[1] = moved2[1];
            if (!needs_rebuild(moved2, strain_since_build, box) && !coupling_step) halo_->update_ghosts(p_);
            lapped.neighbors += lap(clock);
          }
          barrier.arrive_and_wait(team);
          moved2[0] = global_moved2[0];
          moved2[1] = global_moved2[1];
        }
        const bool need_rebuild = needs_rebuild(moved2, strain_since_build, box);
        if (need_rebuild || coupling_step) {
          if (master) {
            stop = true;
            stop_rebuild = need_rebuild;
          }
          stop_here = true;
          break;  // every thread: the decision is the same
        }
        // --- the rest of the step (as after_drift without rebuild, evaluate_forces, half_kick) ---
        if (has_fluid_ && !resolved_ && steps % coupling_interval_ == 0) {
          flow_.update_drag_coefficients_rows(p_, beta_, lo, hi);
          if (master) lapped.coupling += lap(clock);
        }
        set_pair_forces_in_team(p_, list_, model_, box, ambient, dt_, buffers_);  // 2: inside
        if (master) lapped.pairs += lap(clock);
        if (!box.lees_edwards) {
          add_wall_forces_rows(p_, model_, box, wall_velocity_, dt_, wall_candidates_, lo, hi);
          if (master) lapped.walls += lap(clock);
        }
        if (resolved_) {
          coupling_->add_drag_rows_range(p_, stokes_torque, lo, hi);  // drag, buoyancy (Eqs. 14, 18)
          if (master) coupling_->count_drag_step();
        } else if (has_fluid_) {
          flow_.add_forces_rows(p_, beta_, lo, hi);
        }
        if (weight) {
          for (std::size_t i = lo; i < hi; ++i) {
            const double m = 1.0 / p_.inv_mass[i];
            p_.fx[i] += m * g.x;
            p_.fy[i] += m * g.y;
            p_.fz[i] += m * g.z;
          }
        }
        if (master) {
          lapped.coupling += lap(clock);
          done = s + 1;
        }
      }
      // The last step's closing half kick (the earlier ones went into the next step's drift). A
      // region stopped for a rebuild did it in the drift of the step it stopped at.
      if (!stop_here) half_kick_rows(p_, dt_, lo, hi);
      if (master) lapped.integration += lap(clock);
      if (master) {
        time_end = time;
        steps_end = steps;
        le_offset_end = box.le_offset;
      }
    }
  }
  if (refused) {
    team_refused_ = true;
    rebuild = false;
    return 0;
  }
  time_ = time_end;
  steps_ = steps_end;
  box_.le_offset = le_offset_end;
  timers_.integration += lapped.integration;
  timers_.neighbors += lapped.neighbors;
  timers_.pairs += lapped.pairs;
  timers_.walls += lapped.walls;
  timers_.coupling += lapped.coupling;
  stopped = stop;
  rebuild = stop_rebuild;
  return done;
}

}  // namespace slurry
