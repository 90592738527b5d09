#pragma once
// z-profiles of the solid phase: volume fraction from the exact volume of each sphere inside
// each z-slab, and the volume-weighted mean x-velocity of the solid, summed over samples.
#include <vector>

#include "slurry/core/comm.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

// Volume of a sphere (centre zc, radius a) between the planes z = z0 and z = z1.
double sphere_slab_volume(double zc, double a, double z0, double z1);

class SolidProfile {
 public:
  SolidProfile() = default;
  SolidProfile(int bins, double Lz, double area) : bins_(bins), Lz_(Lz), area_(area), vol_(bins, 0.0), mom_(bins, 0.0) {}

  void add_sample(const ParticleSet& p);  // the owned particles (a distributed run: reduce() at the end)
  // Distributed runs: the sums of every rank's own particles (volume and momentum per bin).
  void reduce(const Comm& comm) {
    comm.sum(vol_);
    comm.sum(mom_);
  }
  // Pair shear stress per bin and contribution (Pa), as StressSample::bin_shear.
  void add_stress(const std::vector<double>& bin_shear);
  double shear_stress(int b, int contribution) const;  // time average
  void clear() {
    std::fill(vol_.begin(), vol_.end(), 0.0);
    std::fill(mom_.begin(), mom_.end(), 0.0);
    stress_.clear();
    samples_ = stress_samples_ = 0;
  }

  int bins() const { return bins_; }
  long samples() const { return samples_; }
  double z_center(int b) const { return (b + 0.5) * Lz_ / bins_; }
  double phi(int b) const;         // time-averaged volume fraction of bin b
  double velocity_x(int b) const;  // time-averaged solid x-velocity of bin b

 private:
  int bins_ = 0;
  double Lz_ = 1, area_ = 1;
  std::vector<double> vol_, mom_, stress_;
  long samples_ = 0, stress_samples_ = 0;
  friend struct CheckpointAccess;  // sim/simulation_checkpoint.cpp: save/restore the sums
};

}  // namespace slurry
