#pragma once
// summary.json of a run (README "Outputs"): the time averages over the averaging window with
// their block errors, by contribution, from the bulk stress, both walls and the viscosity field
// of Eq. (47), the convergence of the window (its two halves), and the run's bookkeeping.
#include <nlohmann/json.hpp>

#include "slurry/analysis/scales.hpp"
#include "slurry/core/case.hpp"
#include "slurry/sim/run.hpp"
#include "slurry/sim/run_state.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {

// Fills r (the numbers run_case returns) and returns the summary.
nlohmann::json run_summary(const Case& c, const CaseScales& scales, const Simulation& sim, const RunAccumulators& acc,
                           long total_steps, int threads, RunResult& r);

}  // namespace slurry
