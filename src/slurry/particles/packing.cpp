// Initial packing generator: grow and relax.
//
// 1. Species counts from phi (species_counts), species assigned to particles in random order.
// 2. Random centres (uniform; between the walls), radii scaled by s so that the mixture sits at
//    phi_start: there are overlaps, but few and shallow.
// 3. Growth stages: s is raised so that phi s^3 grows by phi_step, then FIRE relaxes the overlap
//    energy until the largest overlap is a few percent of a_min (or a fixed number of
//    iterations). The relaxation between steps is what keeps the structure random and amorphous:
//    the particles are never given time to order (no thermal motion, no equilibration), and the
//    steps are small enough that no deep overlaps (which would jam the packing early) form.
// 4. At full size, FIRE until the largest overlap is below half the bound; centres are then
//    clamped inside the walls and the overlap is measured independently (max_overlap_of).
// 5. If the energy stops falling at full size, the packing is jammed. Near random close packing
//    it is then "tapped" (packing_relax.hpp, GrowthSchedule): shrunk by 0.05 in phi, let flow
//    as a hard-sphere liquid by Monte Carlo (packing_mc.hpp), grown again; successive taps
//    compact it. Without taps this protocol jams at about 0.643 (periodic, 1:1.4 mixture),
//    and flat walls cost about 0.013 at 25 diameters' height; taps add about 0.01.
// If it is still jammed after max_taps taps, or overlaps so deep that taps cannot help, phi is
// out of reach and the request is refused naming particles.volume_fraction.
#include "slurry/particles/packing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <random>
#include <sstream>

#include "slurry/core/error.hpp"
#include "slurry/particles/packing_mc.hpp"
#include "slurry/particles/packing_relax.hpp"

namespace slurry {

namespace {

std::string str(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + str(v[i]);
  return s + "]";
}

double sphere_volume(double a) { return 4.0 / 3.0 * std::numbers::pi * a * a * a; }

// Checks that species_counts needs: species, shares, box, phi > 0.
void validate_basic(const PackingRequest& r) {
  if (r.radii.empty() || r.radii.size() > 2)
    throw InputError("particles.radii", list(r.radii), "one or two radii (one per species)");
  for (double a : r.radii)
    if (!(a > 0) || !std::isfinite(a))
      throw InputError("particles.radii", list(r.radii), "positive radii");
  if (r.volume_shares.size() != r.radii.size())
    throw InputError("particles.volume_shares", list(r.volume_shares),
                     "one share per species (" + std::to_string(r.radii.size()) + ")");
  double sum = 0;
  for (double w : r.volume_shares) {
    if (!(w >= 0) || !std::isfinite(w))
      throw InputError("particles.volume_shares", list(r.volume_shares), "shares >= 0, summing to 1");
    sum += w;
  }
  if (std::abs(sum - 1) > 1e-6)
    throw InputError("particles.volume_shares", list(r.volume_shares), "shares summing to 1");
  const std::vector<double> box{r.box.x, r.box.y, r.box.z};
  for (double l : box)
    if (!(l > 0) || !std::isfinite(l)) throw InputError("domain.size", list(box), "positive lengths");
  if (!(r.volume_fraction > 0) || !(r.volume_fraction < 1))
    throw InputError("particles.volume_fraction", str(r.volume_fraction), "0 < phi < 1");
}

// Random numbers from the raw 64-bit stream: std::uniform_*_distribution differ between
// standard libraries, this does not.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::size_t uniform_index(std::mt19937_64& rng, std::size_t n) {
  const auto k = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n));
  return std::min(k, n - 1);
}

}  // namespace

std::vector<std::size_t> species_counts(const PackingRequest& r) {
  validate_basic(r);
  const double volume = r.box.x * r.box.y * r.box.z;
  std::vector<std::size_t> n(r.radii.size());
  for (std::size_t s = 0; s < n.size(); ++s)
    n[s] = static_cast<std::size_t>(
        std::llround(r.volume_fraction * volume * r.volume_shares[s] / sphere_volume(r.radii[s])));
  return n;
}

Packing generate_packing(const PackingRequest& request) {
  return packing_detail::generate_packing_with(request, packing_detail::GrowthSchedule{});
}

namespace packing_detail {

Packing generate_packing_with(const PackingRequest& req, const GrowthSchedule& sched) {
  const std::vector<std::size_t> counts = species_counts(req);
  const double phi_req = req.volume_fraction;
  if (phi_req > 0.74)
    throw InputError("particles.volume_fraction", str(phi_req),
                     "a random packing below the densest sphere packing (0.74); random packings "
                     "of one or two sizes jam near 0.64-0.66");
  if (!(req.max_overlap > 0) || !(req.max_overlap < 0.1))
    throw InputError("packing.max_overlap", str(req.max_overlap),
                     "0 < max_overlap < 0.1 (relative to the smallest radius)");

  const double a_min = *std::min_element(req.radii.begin(), req.radii.end());
  const double a_max_si = *std::max_element(req.radii.begin(), req.radii.end());
  const std::vector<double> box_list{req.box.x, req.box.y, req.box.z};
  // Minimum image must be unique for every pair: each periodic side > 4 a_max.
  const bool tight_xy = std::min(req.box.x, req.box.y) <= 4 * a_max_si;
  const bool tight_z = req.walls_z ? req.box.z <= 2 * a_max_si : req.box.z <= 4 * a_max_si;
  if (tight_xy || tight_z)
    throw InputError("domain.size", list(box_list),
                     "periodic sides longer than 4 times the largest radius (" + str(4 * a_max_si) +
                         ") and a wall gap wider than its diameter");

  std::size_t n = 0;
  double solid = 0;
  for (std::size_t s = 0; s < counts.size(); ++s) {
    n += counts[s];
    solid += static_cast<double>(counts[s]) * sphere_volume(req.radii[s]);
  }
  const double volume = req.box.x * req.box.y * req.box.z;
  const double phi = solid / volume;  // the counts' own volume fraction
  if (n == 0)
    throw InputError("particles.volume_fraction", str(phi_req),
                     "a value that gives at least one particle in this box");

  // Internal unit of length: the smallest radius.
  RelaxBox box{req.box.x / a_min, req.box.y / a_min, req.box.z / a_min, req.walls_z};
  std::mt19937_64 rng(req.seed);

  std::vector<int> species;
  species.reserve(n);
  for (std::size_t s = 0; s < counts.size(); ++s) species.insert(species.end(), counts[s], static_cast<int>(s));
  for (std::size_t i = n; i > 1; --i) std::swap(species[i - 1], species[uniform_index(rng, i)]);

  std::vector<double> a(n);
  std::vector<Vec3> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = req.radii[static_cast<std::size_t>(species[i])] / a_min;
    x[i].x = uniform01(rng) * box.lx;
    x[i].y = uniform01(rng) * box.ly;
    x[i].z = req.walls_z ? a[i] + uniform01(rng) * (box.lz - 2 * a[i]) : uniform01(rng) * box.lz;
  }
  const double a_max = a_max_si / a_min;
  const double periodic_min = req.walls_z ? std::min(box.lx, box.ly) : std::min({box.lx, box.ly, box.lz});
  const double skin = std::min(0.3, 0.5 * (0.5 * periodic_min - 2 * a_max));

  OverlapRelaxer relaxer(box, std::move(x), a, skin);
  std::vector<double> radius_mc(n);
  double s = std::cbrt(std::min(sched.phi_start, phi) / phi);
  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](const char* what, const RelaxResult& r) {
    if (sched.verbose)
      std::fprintf(stderr, "packing %s: phi %.4f iterations %zu max overlap %.3g energy %.3g (%.2f s)\n",
                   what, phi * s * s * s, r.iterations, r.max_overlap, r.energy,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  };
  // Hard-sphere Monte Carlo at the current scale. Hard spheres need a configuration free of
  // overlaps: relax well below the bound, then shrink the radii a little, so that the relaxed
  // contacts (gap 0, which block most moves) open into gaps that moves can use.
  double mc_step = 0.05;
  auto liquid = [&](std::size_t sweeps) {
    if (sweeps == 0) return;
    const double tol = 1e-7;
    const RelaxResult r = relaxer.relax(tol, 20000, 1000, 0.02);
    report("pre-liquid", r);
    if (!r.converged) return;  // jammed already: the final relaxation will say so
    const double s_mc = s * (1 - sched.liquid_shrink) - 2 * tol;
    for (std::size_t i = 0; i < n; ++i) radius_mc[i] = s_mc * a[i];
    std::vector<Vec3> xs = relaxer.positions();
    const MonteCarloResult mc = hard_sphere_sweeps(box, xs, radius_mc, sweeps, mc_step, rng);
    mc_step = mc.step;
    if (sched.verbose)
      std::fprintf(stderr, "packing liquid: phi %.4f sweeps %zu acceptance %.3f step %.3g\n",
                   phi * s * s * s, sweeps, mc.acceptance, mc.step);
    relaxer.set_positions(std::move(xs));
  };
  // Growth stages (relaxed, athermal) from the current scale up to full size.
  auto grow = [&]() {
    while (s < 1) {
      const double phi_next = std::min(phi, phi * s * s * s + sched.phi_step);
      s = (phi_next >= phi) ? 1.0 : std::cbrt(phi_next / phi);
      relaxer.set_scale(s);
      report("grow", relaxer.relax(sched.stage_tolerance, sched.stage_iterations));
    }
  };

  relaxer.set_scale(s);
  report("start", relaxer.relax(sched.stage_tolerance, sched.stage_iterations));
  grow();

  // At full size: relax below the bound. If the packing jams, "tap" it: shrink, let it flow as
  // a hard-sphere liquid, regrow (each tap is a fresh, denser-on-average try).
  const double bound = req.max_overlap;  // in units of a_min
  double tolerance = 0.5 * bound;
  double measured = 0;
  std::size_t taps = 0, clamps = 0, taps_since_best = 0;
  double best_energy = HUGE_VAL;
  double a_mean = 0;
  for (double ai : a) a_mean += ai / static_cast<double>(n);
  for (;;) {
    const RelaxResult r =
        relaxer.relax(tolerance, sched.final_iterations, sched.stall_window, sched.stall_drop);
    report("final", r);
    if (!r.converged) {
      // How far above its jamming point the packing sits: with about 3 contacts per particle
      // E/N ~ 1.5 <overlap^2>, and a mean overlap delta compresses the diameters by delta/(2 a).
      const double rms_overlap = std::sqrt(r.energy / (1.5 * static_cast<double>(n)));
      const double excess = 3 * phi * rms_overlap / (2 * a_mean);
      if (r.energy < best_energy) {
        best_energy = r.energy;
        taps_since_best = 0;
      } else {
        ++taps_since_best;
      }
      if (sched.verbose) std::fprintf(stderr, "packing jammed: excess phi ~ %.4f\n", excess);
      if (taps == sched.max_taps || excess > sched.hopeless_excess ||
          taps_since_best > sched.taps_without_progress)
        throw InputError(
            "particles.volume_fraction", str(phi_req),
            "a lower volume fraction: the random packing jams (near phi ~ " +
                str(std::round((phi - excess) * 1000) / 1000) + " here), leaving overlaps up to " +
                str(r.max_overlap) + " of the smallest radius (bound " + str(bound) + ") after " +
                std::to_string(taps) +
                " re-tries; random packings of one or two sizes jam near 0.64-0.66, less between "
                "walls close together (each wall costs about 0.3 diameters of packing)");
      ++taps;
      s = std::cbrt(std::max(phi - sched.tap_depth, 0.5 * phi) / phi);
      relaxer.set_scale(s);
      liquid(sched.tap_sweeps);
      grow();
      continue;
    }
    relaxer.clamp_to_walls();
    measured = max_overlap_of(box, relaxer.positions(), a);
    if (measured <= 0.9 * bound) break;
    tolerance *= 0.25;  // clamping pushed a pair over: relax further
    if (++clamps == 4)
      throw InputError("particles.volume_fraction", str(phi_req),
                       "a lower volume fraction: overlaps stay at " + str(measured) +
                           " of the smallest radius (bound " + str(bound) + ")");
  }

  Packing out;
  out.position.resize(n);
  out.radius.resize(n);
  out.species = std::move(species);
  const std::vector<Vec3>& xu = relaxer.positions();
  auto wrap_si = [](double v, double len) {
    if (v >= len) v -= len;
    if (v < 0) v += len;
    return (v >= len || v < 0) ? 0.0 : v;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double r = req.radii[static_cast<std::size_t>(out.species[i])];
    Vec3 p = xu[i] * a_min;
    p.x = wrap_si(p.x, req.box.x);
    p.y = wrap_si(p.y, req.box.y);
    p.z = req.walls_z ? std::clamp(p.z, r, req.box.z - r) : wrap_si(p.z, req.box.z);
    out.position[i] = p;
    out.radius[i] = r;
  }
  out.achieved_volume_fraction = phi;
  out.max_overlap = max_overlap_of(RelaxBox{req.box.x, req.box.y, req.box.z, req.walls_z},
                                   out.position, out.radius) / a_min;
  return out;
}

}  // namespace packing_detail
}  // namespace slurry
