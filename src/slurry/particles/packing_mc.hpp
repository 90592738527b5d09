#pragma once
// Hard-sphere Monte Carlo for the packing generator (internal to packing.cpp).
//
// Relaxation alone (steepest descent / FIRE while growing) jams where a quench from random
// positions jams, phi ~ 0.64 for a 1:1.4 mixture, and walls lower that. Letting the spheres
// equilibrate as a hard-sphere liquid at an intermediate volume fraction first (phi ~ 0.55-0.58,
// where the liquid still relaxes in a few hundred sweeps) raises the density at which the later
// growth jams (Chaudhuri, Berthier & Sastry, PRL 104, 165701, 2010), and makes the structure an
// equilibrium liquid's rather than an artefact of the growth. Crystallisation of such mixtures
// is far slower than these sweeps.
//
// Metropolis displacement moves, one trial per particle per sweep in index order, accepted iff
// the moved sphere overlaps nothing (no pair, no wall). Serial, so it is deterministic for a
// given random stream whatever the number of threads.
#include <cstddef>
#include <random>
#include <vector>

#include "slurry/particles/packing_geometry.hpp"

namespace slurry::packing_detail {

struct MonteCarloResult {
  double acceptance = 0;  // over all sweeps
  double step = 0;        // final maximum displacement per component
};

// `x` must be free of overlaps at radii `radius`; it stays so. `step`: initial maximum
// displacement per component, adapted towards 30-50% acceptance.
MonteCarloResult hard_sphere_sweeps(const RelaxBox& box, std::vector<Vec3>& x,
                                    const std::vector<double>& radius, std::size_t sweeps,
                                    double step, std::mt19937_64& rng);

}  // namespace slurry::packing_detail
