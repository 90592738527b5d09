#pragma once
// The state of the fluid on its MAC grid (layout: fluid_grid.hpp). Cell-centred: void
// fraction, pressure, drag coefficient per unit volume, solid velocity, body force. On faces:
// the fluid velocity <u>_e, component d on the d-faces.
#include <array>
#include <vector>

namespace slurry {

// One array per component (x, y, z), each on its own faces or in the cells.
using FaceVector = std::array<std::vector<double>, 3>;

struct FluidFields {
  std::vector<double> void_fraction;       // eps = 1 - phi at t^{n+1} (the latest phase fields)
  std::vector<double> void_fraction_old;   // eps at t^n (the last completed step)
  std::vector<double> pressure;            // <p>_e (Pa), mean zero (periodic null space)
  std::vector<double> drag_coefficient;    // n beta (kg m^-3 s^-1), Eq. (24)
  std::array<std::vector<double>, 3> solid_velocity;  // <u>_p (m/s), Eq. (21)
  std::array<std::vector<double>, 3> body_force;      // extra force density (N/m^3)
  std::array<std::vector<double>, 3> velocity;        // <u>_e on faces (m/s)
};

}  // namespace slurry
