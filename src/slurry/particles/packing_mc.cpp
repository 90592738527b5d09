#include "slurry/particles/packing_mc.hpp"

#include <algorithm>
#include <cmath>

namespace slurry::packing_detail {

namespace {
double uniform_pm1(std::mt19937_64& rng) {
  return 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0;
}
}  // namespace

MonteCarloResult hard_sphere_sweeps(const RelaxBox& box, std::vector<Vec3>& x,
                                    const std::vector<double>& radius, std::size_t sweeps,
                                    double step, std::mt19937_64& rng) {
  const std::size_t n = x.size();
  MonteCarloResult result;
  if (n == 0 || sweeps == 0) return result;
  const double r_max = *std::max_element(radius.begin(), radius.end());
  // Longest displacement allowed: beyond half a periodic side the minimum image breaks.
  const double step_cap = 0.5 * r_max;
  step = std::min(step, step_cap);
  CellList cells;
  // A copy of the centres and radii sorted by cell (per sweep), kept current as spheres move, so
  // that a trial's overlap test reads nearby memory instead of one cache line per candidate.
  // Whether a trial overlaps anything does not depend on the order the candidates are tested in.
  std::vector<Vec3> xs(n);
  std::vector<double> rs(n);
  std::vector<unsigned> slot_of(n);
  std::size_t accepted_total = 0;
  for (std::size_t sweep = 0; sweep < sweeps; ++sweep) {
    // Each sphere moves at most once per sweep, by at most sqrt(3) step, so cells of
    // 2 r_max + 2 sqrt(3) step binned at the start of the sweep hold every possible contact.
    cells.build(CellGrid(box, 2 * r_max + 2 * std::sqrt(3.0) * step), x);
    for (std::size_t k = 0; k < n; ++k) {
      const unsigned j = cells.members[k];
      xs[k] = x[j];
      rs[k] = radius[j];
      slot_of[j] = static_cast<unsigned>(k);
    }
    std::size_t accepted = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = uniform_pm1(rng) * step, dy = uniform_pm1(rng) * step,
                   dz = uniform_pm1(rng) * step;
      const double ri = radius[i];
      Vec3 trial{x[i].x + dx, x[i].y + dy, x[i].z + dz};
      if (box.walls_z && (trial.z < ri || trial.z > box.lz - ri)) continue;
      trial = wrap(box, trial);
      int stencil[27];
      const int ns = cells.grid.stencil(cells.cell_of[i], !box.walls_z, stencil);
      bool free = true;
      for (int q = 0; q < ns && free; ++q) {
        const auto c = static_cast<std::size_t>(stencil[q]);
        for (std::size_t k = cells.start[c]; k < cells.start[c + 1]; ++k) {
          if (cells.members[k] == i) continue;
          const double rc = ri + rs[k];
          if (norm2(min_image(box, trial - xs[k])) < rc * rc) { free = false; break; }
        }
      }
      if (free) {
        x[i] = trial;
        xs[slot_of[i]] = trial;
        ++accepted;
      }
    }
    accepted_total += accepted;
    const double rate = static_cast<double>(accepted) / static_cast<double>(n);
    if (rate > 0.5) step = std::min(step * 1.1, step_cap);
    else if (rate < 0.3) step *= 0.9;
  }
  result.acceptance = static_cast<double>(accepted_total) / static_cast<double>(n * sweeps);
  result.step = step;
  return result;
}

}  // namespace slurry::packing_detail
