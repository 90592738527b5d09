#pragma once
// Time averages over the averaging window of the resolved run's per-layer fields (the data of
// the paper's Fig. 2, time-averaged): fluid and solid x-velocity, fluid and suspension shear
// rate, |gd_m| (Eq. 48), phi and the layer mean of the viscosity field (Eq. 47), from the
// ViscosityField of each sample. Also the instantaneous snapshot of one sample as CSV.
#include <string>
#include <vector>

#include "slurry/rheology/viscosity_field.hpp"

namespace slurry {

class FieldProfile {
 public:
  // fluid_shear: the fluid's shear stress per layer (Pa), Simulation's fluid_shear_stress_profile.
  void add(const ViscosityField& f, const std::vector<double>& fluid_shear);
  bool empty() const { return samples_ == 0; }
  int layers() const { return static_cast<int>(fluid_ux_.size()); }
  double fluid_ux(int k) const { return fluid_ux_[k] / samples_; }
  double solid_ux(int k) const { return solid_ux_[k] / samples_; }
  double fluid_shear_rate(int k) const { return fluid_sr_[k] / samples_; }
  double suspension_shear_rate(int k) const { return susp_sr_[k] / samples_; }
  double shear_rate(int k) const { return sr_[k] / samples_; }
  double phi(int k) const { return phi_[k] / samples_; }
  double fluid_shear_stress(int k) const { return tau_[k] / samples_; }
  // Mean of Eq. (47) over the samples in which the layer had a finite value (0 if none).
  double eta(int k) const { return eta_n_[k] > 0 ? eta_[k] / eta_n_[k] : 0.0; }

  template <class Ar>
  void io(Ar& ar) {
    ar.value("samples", samples_);
    ar.array("fluid_ux", fluid_ux_);
    ar.array("solid_ux", solid_ux_);
    ar.array("fluid_shear_rate", fluid_sr_);
    ar.array("suspension_shear_rate", susp_sr_);
    ar.array("shear_rate", sr_);
    ar.array("phi", phi_);
    ar.array("eta", eta_);
    ar.array("eta_samples", eta_n_);
    ar.array("fluid_shear_stress", tau_);
  }

 private:
  double samples_ = 0;
  std::vector<double> fluid_ux_, solid_ux_, fluid_sr_, susp_sr_, sr_, phi_, eta_, eta_n_, tau_;
};

// One sample's layers as CSV: z, u_x_fluid, u_x_solid, shear_rate_fluid, shear_rate_suspension,
// shear_rate_eq48, phi, eta_r_field (empty where the layer's local shear rate vanished), with
// the nominal shear rate and the wall velocity for normalising (Fig. 2 plots u/U_wall and
// gd_e / gd_nominal).
std::string field_snapshot_csv(const ViscosityField& f, double Lz, double strain, double nominal_shear_rate,
                               double wall_velocity);

}  // namespace slurry
