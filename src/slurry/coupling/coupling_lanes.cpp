// The coupling's kernels at 2, 4 or 8 particles or cells per register (coupling_lanes.hpp): u_e(x_r)
// and the drag table. The kernels, coupling_lanes.inc, are included once per width, in a namespace
// with its vector types and, for AVX2 and AVX-512, under a target pragma; which width runs is chosen
// at run time with the pair kernel's (packed_pair_lanes). Built with -ffp-contract=off
// (CMakeLists.txt): no width may fuse a multiply and an add that the scalar forms round twice.
#include "slurry/coupling/coupling_lanes.hpp"

#include <cmath>
#include <string>

#include "slurry/core/error.hpp"
#include "slurry/core/fast_math.hpp"
#include "slurry/coupling/drag.hpp"
#include "slurry/interactions/pair_forces.hpp"

#pragma GCC diagnostic ignored "-Wpsabi"  // vector arguments of internal functions only

namespace slurry {

namespace {

namespace lanes2 {
constexpr int kW = 2;
using V = double __attribute__((vector_size(8 * kW)));
using L = long __attribute__((vector_size(8 * kW)));
#include "slurry/coupling/coupling_lanes.inc"
}  // namespace lanes2

#pragma GCC push_options
#pragma GCC target("avx2")
namespace lanes4 {
constexpr int kW = 4;
using V = double __attribute__((vector_size(8 * kW)));
using L = long __attribute__((vector_size(8 * kW)));
#include "slurry/coupling/coupling_lanes.inc"
}  // namespace lanes4
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq")
namespace lanes8 {
constexpr int kW = 8;
using V = double __attribute__((vector_size(8 * kW)));
using L = long __attribute__((vector_size(8 * kW)));
#include "slurry/coupling/coupling_lanes.inc"
}  // namespace lanes8
#pragma GCC pop_options

void scalar_rows(const FluidSolver& fluid, const double* x, const double* y, const double* z, std::size_t lo,
                 std::size_t hi, double* ux, double* uy, double* uz) {
  for (std::size_t r = lo; r < hi; ++r) {
    const Vec3 v = fluid.velocity_at({x[r], y[r], z[r]});
    ux[r] = v.x;
    uy[r] = v.y;
    uz[r] = v.z;
  }
}

int lanes_of_the_run(int lanes) {
  if (lanes == 0) lanes = packed_pair_lanes();
  if (lanes != 1 && !packed_pair_lanes_available(lanes))
    throw InputError("coupling kernel lanes", std::to_string(lanes), "1, or a width this CPU has (2, 4, 8)");
  return lanes;
}

}  // namespace

void sample_fluid_velocity(const FluidSolver& fluid, const double* x, const double* y, const double* z,
                           std::size_t lo, std::size_t hi, double* ux, double* uy, double* uz, int lanes) {
  lanes = lanes_of_the_run(lanes);
  if (hi <= lo) return;
  const std::size_t whole = lanes > 1 ? lo + (hi - lo) / static_cast<std::size_t>(lanes) * lanes : lo;
  if (lanes == 2) lanes2::velocity_rows(fluid, x, y, z, lo, whole, ux, uy, uz);
  if (lanes == 4) lanes4::velocity_rows(fluid, x, y, z, lo, whole, ux, uy, uz);
  if (lanes == 8) lanes8::velocity_rows(fluid, x, y, z, lo, whole, ux, uy, uz);
  scalar_rows(fluid, x, y, z, whole, hi, ux, uy, uz);
}

void di_felice_table(double a, const double* slip, const double* eps, const char* holds, std::size_t n, double rho,
                     double eta, double* out, int lanes) {
  lanes = lanes_of_the_run(lanes);
  if (lanes == 2) lanes2::drag_table_rows(a, slip, eps, holds, n, rho, eta, out);
  if (lanes == 4) lanes4::drag_table_rows(a, slip, eps, holds, n, rho, eta, out);
  if (lanes == 8) lanes8::drag_table_rows(a, slip, eps, holds, n, rho, eta, out);
  if (lanes == 1)
    for (std::size_t c = 0; c < n; ++c)
      if (holds[c]) out[c] = di_felice_beta(a, slip[c], eps[c], rho, eta);
}

}  // namespace slurry
