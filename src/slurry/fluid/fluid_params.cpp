#include "slurry/fluid/fluid_params.hpp"

#include <cmath>
#include <string>

#include <fmt/core.h>

#include "slurry/core/error.hpp"

namespace slurry {

namespace {
std::string vec_str(const Vec3& v) { return fmt::format("[{:g}, {:g}, {:g}]", v.x, v.y, v.z); }
bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

void validate(const FluidParams& p) {
  if (!(finite(p.box_size) && p.box_size.x > 0 && p.box_size.y > 0 && p.box_size.z > 0))
    throw InputError("domain.size", vec_str(p.box_size), "three positive lengths (m)");
  if (p.cells[0] < 1 || p.cells[1] < 1 || p.cells[2] < 2)
    throw InputError("domain.cells", fmt::format("[{}, {}, {}]", p.cells[0], p.cells[1], p.cells[2]),
                     "nx >= 1, ny >= 1, nz >= 2");
  if (!(std::isfinite(p.viscosity) && p.viscosity > 0))
    throw InputError("fluid.viscosity", fmt::format("{:g}", p.viscosity), "a positive viscosity (Pa s)");
  if (!(std::isfinite(p.density) && p.density > 0))
    throw InputError("fluid.density", fmt::format("{:g}", p.density), "a positive density (kg/m^3)");
  if (!finite(p.gravity)) throw InputError("fluid.gravity", vec_str(p.gravity), "three finite numbers (m/s^2)");
  if (p.partition != "auto" && p.partition != "whole" && p.partition != "bricks" && p.partition != "z-slabs")
    throw InputError("fluid.partition", p.partition, "\"auto\", \"whole\", \"bricks\" or \"z-slabs\"");
  if (!finite(p.top_wall_velocity) || p.top_wall_velocity.z != 0.0)
    throw InputError("domain.wall_velocity", vec_str(p.top_wall_velocity),
                     "finite, in the wall plane (z-component 0)");
  if (!(std::isfinite(p.bg_D) && p.bg_D >= 0))
    throw InputError("fluid.bg_D", fmt::format("{:g}", p.bg_D), ">= 0 (Batchelor-Green: 2.5)");
  if (!(std::isfinite(p.bg_F) && p.bg_F >= 0))
    throw InputError("fluid.bg_F", fmt::format("{:g}", p.bg_F), ">= 0 (Batchelor-Green: 7.6)");
  if (!(p.momentum_tolerance > 0 && p.momentum_tolerance <= 1e-3))
    throw InputError("fluid.momentum_tolerance", fmt::format("{:g}", p.momentum_tolerance), "in (0, 1e-3]");
  if (!(p.pressure_tolerance > 0 && p.pressure_tolerance <= 1e-3))
    throw InputError("fluid.pressure_tolerance", fmt::format("{:g}", p.pressure_tolerance), "in (0, 1e-3]");
  if (p.max_iterations < 1)
    throw InputError("fluid.max_iterations", std::to_string(p.max_iterations), ">= 1");
}

}  // namespace slurry
