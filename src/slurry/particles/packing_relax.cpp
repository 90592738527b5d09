#include "slurry/particles/packing_relax.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace slurry::packing_detail {

OverlapRelaxer::OverlapRelaxer(RelaxBox box, std::vector<Vec3> position,
                               std::vector<double> full_radius, double skin)
    : box_(box), n_(position.size()), x_(std::move(position)), v_(n_), f_(n_), x_ref_(n_),
      a_(std::move(full_radius)), id_(n_), slot_of_(n_), skin_(skin), parallel_(n_ >= kParallelMin) {
  for (double a : a_) a_max_ = std::max(a_max_, a);
  for (auto& p : x_) p = wrap(p);
  for (std::size_t i = 0; i < n_; ++i) id_[i] = slot_of_[i] = static_cast<unsigned>(i);
  nb_start_.assign(n_ + 1, 0);
  term_.assign(n_, Partial{});
  partial_.assign((n_ + kBlock - 1) / kBlock, Partial{});
}

void OverlapRelaxer::set_scale(double s) { scale_ = s; }

void OverlapRelaxer::set_positions(std::vector<Vec3> x) {
  for (std::size_t k = 0; k < n_; ++k) x_[k] = wrap(x[id_[k]]);
  need_build_ = true;
}

const std::vector<Vec3>& OverlapRelaxer::positions() const {
  x_by_id_.resize(n_);
  for (std::size_t k = 0; k < n_; ++k) x_by_id_[id_[k]] = x_[k];
  return x_by_id_;
}

Vec3 OverlapRelaxer::min_image(Vec3 d) const { return packing_detail::min_image(box_, d); }
Vec3 OverlapRelaxer::wrap(Vec3 p) const { return packing_detail::wrap(box_, p); }

void OverlapRelaxer::sort_by_cell(const CellGrid& grid) {
  cells_.build(grid, x_);  // slots grouped by cell, in slot order within a cell
  std::vector<unsigned>& order = cells_.members;
  // Within a cell, ascending id (the order the unsorted relaxation listed neighbours in). Most
  // particles stay in their cell between builds, so the runs are short and nearly sorted.
  for (std::size_t c = 0; c < grid.count(); ++c) {
    for (std::size_t k = cells_.start[c] + 1; k < cells_.start[c + 1]; ++k) {
      const unsigned slot = order[k];
      const unsigned id = id_[slot];
      std::size_t m = k;
      for (; m > cells_.start[c] && id_[order[m - 1]] > id; --m) order[m] = order[m - 1];
      order[m] = slot;
    }
  }
  x_scratch_.resize(n_);
  a_scratch_.resize(n_);
  id_scratch_.resize(n_);
  for (std::size_t k = 0; k < n_; ++k) x_scratch_[k] = x_[order[k]];
  std::swap(x_, x_scratch_);
  for (std::size_t k = 0; k < n_; ++k) x_scratch_[k] = v_[order[k]];
  std::swap(v_, x_scratch_);
  for (std::size_t k = 0; k < n_; ++k) a_scratch_[k] = a_[order[k]];
  std::swap(a_, a_scratch_);
  for (std::size_t k = 0; k < n_; ++k) id_scratch_[k] = id_[order[k]];
  std::swap(id_, id_scratch_);
  for (std::size_t k = 0; k < n_; ++k) slot_of_[id_[k]] = static_cast<unsigned>(k);
  // The cell list of the sorted storage: the same cells, members now in slot order.
  for (std::size_t k = 0; k < n_; ++k) id_scratch_[k] = static_cast<unsigned>(cells_.cell_of[order[k]]);
  for (std::size_t k = 0; k < n_; ++k) {
    cells_.cell_of[k] = static_cast<int>(id_scratch_[k]);
    order[k] = static_cast<unsigned>(k);
  }
}

void OverlapRelaxer::build_neighbors() {
  sort_by_cell(CellGrid(box_, 2 * scale_ * a_max_ + skin_));
  // Two passes over the same stencil: count, then fill, so the list is CSR.
  auto visit = [&](std::size_t i, auto&& on_neighbor) {
    int stencil[27];
    const int ns = cells_.grid.stencil(cells_.cell_of[i], !box_.walls_z, stencil);
    const Vec3 xi = x_[i];
    const double ri = scale_ * a_[i] + skin_;
    for (int q = 0; q < ns; ++q) {
      const auto cc = static_cast<std::size_t>(stencil[q]);
      for (std::size_t j = cells_.start[cc]; j < cells_.start[cc + 1]; ++j) {
        if (j == i) continue;
        const Vec3 d = min_image(xi - x_[j]);
        const double rc = ri + scale_ * a_[j];
        if (norm2(d) < rc * rc) on_neighbor(static_cast<unsigned>(j));
      }
    }
  };
  const auto n = static_cast<std::ptrdiff_t>(n_);
#pragma omp parallel for schedule(static) if (parallel_)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::size_t count = 0;
    visit(i, [&](unsigned) { ++count; });
    nb_start_[i + 1] = count;
  }
  nb_start_[0] = 0;
  for (std::size_t i = 0; i < n_; ++i) nb_start_[i + 1] += nb_start_[i];
  if (nb_.size() < nb_start_[n_]) nb_.resize(nb_start_[n_] + nb_start_[n_] / 4);
#pragma omp parallel for schedule(static) if (parallel_)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::size_t k = nb_start_[i];
    visit(i, [&](unsigned j) { nb_[k++] = j; });
  }
  x_ref_ = x_;
  scale_ref_ = scale_;
  need_build_ = false;
}

void OverlapRelaxer::maybe_rebuild() {
  if (need_build_ || scale_ref_ < 0) {
    build_neighbors();
    return;
  }
  double max_d2 = 0;
  const auto n = static_cast<std::ptrdiff_t>(n_);
#pragma omp parallel for schedule(static) reduction(max : max_d2) if (parallel_)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    max_d2 = std::max(max_d2, norm2(min_image(x_[i] - x_ref_[i])));
  }
  // A pair comes closer by at most twice the largest displacement, and its contact distance
  // grew by at most 2 a_max (s - s_ref).
  if (2 * std::sqrt(max_d2) + 2 * a_max_ * std::max(0.0, scale_ - scale_ref_) >= skin_) build_neighbors();
}

double OverlapRelaxer::compute_forces(double& energy, double& power, double& f2, double& v2) {
  maybe_rebuild();
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const auto nblocks = static_cast<std::ptrdiff_t>(partial_.size());
  const double s = scale_;
#pragma omp parallel if (parallel_)
  {
    // Per particle, in storage order; the terms of the sums go to the particle's id.
#pragma omp for schedule(static)
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      const Vec3 xi = x_[i];
      const double ri = s * a_[i];
      Vec3 f{0, 0, 0};
      double e = 0, mo = 0;
      for (std::size_t k = nb_start_[i]; k < nb_start_[i + 1]; ++k) {
        const unsigned j = nb_[k];
        const Vec3 d = min_image(xi - x_[j]);
        const double rc = ri + s * a_[j];
        const double r2 = norm2(d);
        if (r2 < rc * rc) {
          const double dist = std::sqrt(r2);
          const double ov = rc - dist;
          // Coincident centres (possible only at random start) push apart along x.
          if (dist > 0) f += d * (ov / dist);
          else f.x += (id_[j] < id_[i] ? ov : -ov);
          e += 0.25 * ov * ov;  // half of 1/2 ov^2: the pair is visited from both sides
          mo = std::max(mo, ov);
        }
      }
      if (box_.walls_z) {
        const double lo = ri - xi.z;
        const double hi = xi.z - (box_.lz - ri);
        if (lo > 0) { f.z += lo; e += 0.5 * lo * lo; mo = std::max(mo, lo); }
        if (hi > 0) { f.z -= hi; e += 0.5 * hi * hi; mo = std::max(mo, hi); }
      }
      f_[i] = f;
      term_[id_[i]] = Partial{e, dot(f, v_[i]), norm2(f), norm2(v_[i]), mo};
    }
    // Sums over fixed blocks of ids, each in id order.
#pragma omp for schedule(static)
    for (std::ptrdiff_t b = 0; b < nblocks; ++b) {
      Partial p{0, 0, 0, 0, 0};
      const std::size_t begin = static_cast<std::size_t>(b) * kBlock;
      const std::size_t end = std::min(n_, begin + kBlock);
      for (std::size_t i = begin; i < end; ++i) {
        const Partial& t = term_[i];
        p.energy += t.energy;
        p.power += t.power;
        p.f2 += t.f2;
        p.v2 += t.v2;
        p.max_overlap = std::max(p.max_overlap, t.max_overlap);
      }
      partial_[static_cast<std::size_t>(b)] = p;
    }
  }
  energy = power = f2 = v2 = 0;
  double mo = 0;
  for (const Partial& p : partial_) {
    energy += p.energy;
    power += p.power;
    f2 += p.f2;
    v2 += p.v2;
    mo = std::max(mo, p.max_overlap);
  }
  return mo;
}

RelaxResult OverlapRelaxer::relax(double tolerance, std::size_t max_iterations,
                                  std::size_t stall_window, double min_drop) {
  // FIRE parameters (Bitzek 2006 / Guenole 2020). With unit masses and unit spring constant a
  // particle with z contacts has a stiffest mode near 2z, so dt_max ~ 0.3 stays stable.
  constexpr double dt_max = 0.3, dt_min = 0.005, f_inc = 1.1, f_dec = 0.5, alpha0 = 0.1,
                   f_alpha = 0.99;
  constexpr std::size_t n_delay = 5;
  double dt = 0.1, alpha = alpha0;
  std::size_t n_positive = 0;
  std::fill(v_.begin(), v_.end(), Vec3{0, 0, 0});

  RelaxResult r;
  double window_energy = -1;
  const auto n = static_cast<std::ptrdiff_t>(n_);
  for (std::size_t it = 0;; ++it) {
    double energy, power, f2, v2;
    const double mo = compute_forces(energy, power, f2, v2);
    r.max_overlap = mo;
    r.energy = energy;
    r.iterations = it;
    if (mo < tolerance) { r.converged = true; break; }
    if (it >= max_iterations) break;
    if (stall_window > 0 && it % stall_window == 0) {
      if (window_energy >= 0 && energy > (1 - min_drop) * window_energy) { r.stalled = true; break; }
      window_energy = energy;
    }

    bool uphill = false;
    if (power > 0) {
      if (++n_positive > n_delay) {
        dt = std::min(dt * f_inc, dt_max);
        alpha *= f_alpha;
      }
    } else {
      n_positive = 0;
      uphill = true;
      if (it > n_delay) {
        dt = std::max(dt * f_dec, dt_min);
        alpha = alpha0;
      }
    }
    const double mix = (f2 > 0) ? alpha * std::sqrt(v2 / f2) : 0.0;
    const double keep = 1 - alpha;
#pragma omp parallel for schedule(static) if (parallel_)
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      Vec3 v = v_[i];
      Vec3 x = x_[i];
      if (uphill) {
        x -= v * (0.5 * dt);  // FIRE 2.0: step back half a step, stop
        v = Vec3{0, 0, 0};
      } else {
        v = v * keep + f_[i] * mix;
      }
      v += f_[i] * dt;
      x += v * dt;
      v_[i] = v;
      x_[i] = wrap(x);
    }
  }
  return r;
}

void OverlapRelaxer::clamp_to_walls() {
  if (!box_.walls_z) return;
  for (std::size_t i = 0; i < n_; ++i) {
    const double r = scale_ * a_[i];
    x_[i].z = std::clamp(x_[i].z, r, box_.lz - r);
  }
}

double max_overlap_of(const RelaxBox& box, const std::vector<Vec3>& position,
                      const std::vector<double>& radius) {
  const std::size_t n = position.size();
  if (n == 0) return 0;
  const double a_max = *std::max_element(radius.begin(), radius.end());
  std::vector<Vec3> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = wrap(box, position[i]);
  CellList cells;
  cells.build(CellGrid(box, 2 * a_max), x);
  // A copy sorted by cell, so that the stencil reads nearby memory. A maximum does not depend on
  // the order it is taken in, and each pair is still visited once (from the lower slot), with
  // the same separation up to its sign: the same value as over the caller's order.
  std::vector<Vec3> xs(n);
  std::vector<double> rs(n);
  for (std::size_t k = 0; k < n; ++k) {
    xs[k] = x[cells.members[k]];
    rs[k] = radius[cells.members[k]];
  }
  double worst = 0;
  const auto nc = static_cast<std::ptrdiff_t>(cells.grid.count());
#pragma omp parallel for schedule(static) reduction(max : worst) if (n >= kParallelMin)
  for (std::ptrdiff_t ci = 0; ci < nc; ++ci) {
    int stencil[27];
    const int ns = cells.grid.stencil(static_cast<int>(ci), !box.walls_z, stencil);
    const auto c = static_cast<std::size_t>(ci);
    for (std::size_t i = cells.start[c]; i < cells.start[c + 1]; ++i) {
      for (int q = 0; q < ns; ++q) {
        const auto cc = static_cast<std::size_t>(stencil[q]);
        for (std::size_t j = cells.start[cc]; j < cells.start[cc + 1]; ++j) {
          if (j <= i) continue;
          worst = std::max(worst, rs[i] + rs[j] - norm(min_image(box, xs[i] - xs[j])));
        }
      }
      if (box.walls_z) {
        worst = std::max(worst, rs[i] - xs[i].z);
        worst = std::max(worst, xs[i].z - (box.lz - rs[i]));
      }
    }
  }
  return std::max(worst, 0.0);
}

}  // namespace slurry::packing_detail
