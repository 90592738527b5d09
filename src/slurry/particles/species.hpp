#pragma once
// Per-species constants (radius, asperity, mass, moment of inertia of a solid sphere).
#include <numbers>
#include <vector>

namespace slurry {

struct Species {
  double radius = 0;
  double asperity = 0;  // half-width delta_r/2 (the asperity height above the sphere)
  double mass = 0;
  double inertia = 0;   // 2/5 m a^2

  static Species make(double radius, double asperity, double density) {
    const double m = density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    return {radius, asperity, m, 0.4 * m * radius * radius};
  }
};

}  // namespace slurry
