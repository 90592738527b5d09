#pragma once
// Everything the run loop (run.cpp) accumulates between its steps: the sample series, the
// averaged profiles and separation sums, the timeseries text, the output bookkeeping and the
// last completed step. It is checkpointed as a whole (group /run, docs/checkpoint.md), so that a
// restarted run continues the loop at step + 1 with the same sampling schedule and the same sums.
//
// Adding an accumulator: add the member here AND a line to io() below; nothing else is needed
// for it to survive a restart (tests/unit/test_checkpoint.cpp compares restarted and
// uninterrupted runs through the binary).
#include <string>
#include <vector>

#include "slurry/rheology/field_profile.hpp"
#include "slurry/rheology/profiles.hpp"
#include "slurry/sim/simulation_checkpoint.hpp"

namespace slurry {

struct RunAccumulators {
  long step = 0;             // last completed step of the loop (0: none yet)
  long samples_written = 0;  // timeseries rows so far
  double wall_seconds = 0;   // wall time of the earlier segments of a restarted run (s)
  std::string timeseries;    // timeseries.csv, header included
  // Viscosity samples (relative) in the averaging window, by contribution.
  std::vector<double> w_total, w_fluid, w_contact, w_repulsion, w_lubrication, w_wall;
  SolidProfile profile;
  // Separation statistics over the averaging window (Eq. 61 and the histogram of Fig. 6a).
  double hbar_num = 0, hbar_den = 0, separation_range = 0;
  std::vector<double> sep_count, sep_force;
  // Resolved fluid: the viscosity field of Eq. (47) (domain mean and rate-weighted ratio per
  // sample), the bottom-wall viscosity, the time-averaged layer fields, snapshots written.
  std::vector<double> w_field, w_field_ratio, w_wall_bottom;
  FieldProfile field;
  long snapshots_written = 0;
  // The step-to-step alternation of the lubrication stress per sample in the window (relative;
  // Simulation::step_sampled): a time step above the lubricated network's stability limit.
  std::vector<double> w_lubrication_alternation;
  std::vector<double> vtk_times;  // time of each VTK frame written; frame k is vtk/particles_{k:06d}.vtu

  // Empties the averaging window (a restart that moves run.average_from to the checkpoint's strain
  // or later: none of the new window's samples has been taken). The timeseries and the output
  // bookkeeping stay.
  void clear_window(int bins, double Lz, double area) {
    w_total.clear(), w_fluid.clear(), w_contact.clear(), w_repulsion.clear(), w_lubrication.clear();
    w_wall.clear(), w_field.clear(), w_field_ratio.clear(), w_wall_bottom.clear();
    w_lubrication_alternation.clear();
    profile = SolidProfile(bins, Lz, area);
    hbar_num = hbar_den = 0;
    sep_count.clear(), sep_force.clear();
    field = FieldProfile{};
  }

  template <class Ar>
  void io(Ar& ar) {
    ar.value("step", step);
    ar.value("samples_written", samples_written);
    ar.value("wall_seconds", wall_seconds);
    ar.value("timeseries", timeseries);
    ar.array("w_total", w_total);
    ar.array("w_fluid", w_fluid);
    ar.array("w_contact", w_contact);
    ar.array("w_repulsion", w_repulsion);
    ar.array("w_lubrication", w_lubrication);
    ar.array("w_wall", w_wall);
    ar.group("profile", [&] { checkpoint_io(ar, profile); });
    ar.value("hbar_num", hbar_num);
    ar.value("hbar_den", hbar_den);
    ar.value("separation_range", separation_range);
    ar.array("sep_count", sep_count);
    ar.array("sep_force", sep_force);
    ar.array("vtk_times", vtk_times);
    ar.array("w_field", w_field);
    ar.array("w_field_ratio", w_field_ratio);
    ar.array("w_wall_bottom", w_wall_bottom);
    ar.group("field", [&] { field.io(ar); });
    ar.value("snapshots_written", snapshots_written);
    ar.array("w_lubrication_alternation", w_lubrication_alternation);
  }
};

}  // namespace slurry
