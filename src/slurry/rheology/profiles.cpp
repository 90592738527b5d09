#include "slurry/rheology/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slurry {

double sphere_slab_volume(double zc, double a, double z0, double z1) {
  // integral of pi (a^2 - (z - zc)^2) dz over [z0, z1] clipped to the sphere
  const double lo = std::max(z0 - zc, -a), hi = std::min(z1 - zc, a);
  if (hi <= lo) return 0.0;
  auto F = [a](double u) { return a * a * u - u * u * u / 3.0; };
  return std::numbers::pi * (F(hi) - F(lo));
}

void SolidProfile::add_sample(const ParticleSet& p) {
  const double dz = Lz_ / bins_;
  for (std::size_t i = 0; i < p.owned(); ++i) {
    const double a = p.radius[i], zc = p.z[i];
    const int b0 = std::max(0, static_cast<int>(std::floor((zc - a) / dz)));
    const int b1 = std::min(bins_ - 1, static_cast<int>(std::floor((zc + a) / dz)));
    for (int b = b0; b <= b1; ++b) {
      const double v = sphere_slab_volume(zc, a, b * dz, (b + 1) * dz);
      vol_[b] += v;
      mom_[b] += v * p.vx[i];
    }
  }
  ++samples_;
}

double SolidProfile::phi(int b) const {
  if (samples_ == 0) return 0.0;
  return vol_[b] / (area_ * Lz_ / bins_ * static_cast<double>(samples_));
}

double SolidProfile::velocity_x(int b) const { return vol_[b] > 0 ? mom_[b] / vol_[b] : 0.0; }

}  // namespace slurry

namespace slurry {

void SolidProfile::add_stress(const std::vector<double>& bin_shear) {
  if (stress_.size() != bin_shear.size()) stress_.assign(bin_shear.size(), 0.0);
  for (std::size_t k = 0; k < bin_shear.size(); ++k) stress_[k] += bin_shear[k];
  ++stress_samples_;
}

double SolidProfile::shear_stress(int b, int contribution) const {
  const std::size_t k = static_cast<std::size_t>(b) * 3 + static_cast<std::size_t>(contribution);
  if (stress_samples_ == 0 || k >= stress_.size()) return 0.0;
  return stress_[k] / static_cast<double>(stress_samples_);
}

}  // namespace slurry
