#pragma once
// The simulation box: periodic in x and y; in z either flat walls at z = 0 (fixed) and z = Lz
// (moving in x), or Lees-Edwards periodic images displaced in x by the accumulated shear.
#include <cmath>

#include "slurry/core/vec3.hpp"

namespace slurry {

struct Box {
  Vec3 L;                      // Lx, Ly, Lz
  Vec3 inv_L{1, 1, 1};         // 1/Lx, 1/Ly, 1/Lz (kept by set_size: the pair loop multiplies)
  bool lees_edwards = false;   // periodic in z with sheared images
  double le_offset = 0;        // x-displacement of the image above (+Lz), in [0, Lx)
  double le_velocity = 0;      // x-velocity of the image above, gamma-dot Lz

  void set_size(const Vec3& size) {
    L = size;
    inv_L = {1.0 / size.x, 1.0 / size.y, 1.0 / size.z};
  }

  // Minimum-image separation d = x_s - x_r; `zshift` gets -1, 0 or +1: the z-image of s used
  // (its velocity then differs by zshift * le_velocity in x).
  Vec3 minimum_image(Vec3 d, int& zshift) const {
    zshift = 0;
    if (lees_edwards) {
      if (d.z > 0.5 * L.z) { d.z -= L.z; d.x -= le_offset; zshift = -1; }
      else if (d.z < -0.5 * L.z) { d.z += L.z; d.x += le_offset; zshift = 1; }
      if (zshift != 0) d.x -= L.x * std::nearbyint(d.x * inv_L.x);  // the offset can be up to Lx
    }
    // Positions are kept within a fraction of the skin of the box (wrapped at every rebuild), so
    // |d| < 1.5 L and one compare-and-subtract per axis finds the nearest image (cheaper than
    // nearbyint, which portable x86-64 code calls in libm). One test of |d| per axis (the pair
    // loop's common case, no shift, is one compare): d - copysign(L, d) is d - L or exactly d + L.
    return minimum_image_xy(d);
  }

  // The x-y part of minimum_image, all of it without Lees-Edwards images (the packed pair pass
  // chooses at compile time, so its screening loop has no per-pair Lees-Edwards test).
  Vec3 minimum_image_xy(Vec3 d) const {
    if (std::abs(d.x) > 0.5 * L.x) d.x -= std::copysign(L.x, d.x);
    if (std::abs(d.y) > 0.5 * L.y) d.y -= std::copysign(L.y, d.y);
    return d;
  }

  // Wraps a position into the primary box; for Lees-Edwards, a crossing in z shifts x by the
  // offset and returns the x-velocity change (-+ le_velocity) through dvx.
  void wrap(double& x, double& y, double& z, double& dvx) const {
    dvx = 0;
    if (lees_edwards) {
      if (z >= L.z) { z -= L.z; x -= le_offset; dvx = -le_velocity; }
      else if (z < 0) { z += L.z; x += le_offset; dvx = le_velocity; }
    }
    // Most centres are inside already (wrap runs at every coupling of the resolved fluid): the
    // division and floor only for the others (for a centre in [0, L) they would subtract 0).
    if (!(x >= 0 && x < L.x)) {
      x -= L.x * std::floor(x / L.x);
      if (x >= L.x) x -= L.x;  // floor round-off at the upper edge
    }
    if (!(y >= 0 && y < L.y)) {
      y -= L.y * std::floor(y / L.y);
      if (y >= L.y) y -= L.y;
    }
  }
};

}  // namespace slurry
