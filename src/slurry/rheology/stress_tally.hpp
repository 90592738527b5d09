#pragma once
// Sums of the pair virial by contribution, sigma_ij V = -sum_pairs (x_r - x_s)_i (f_rs)_j, with
// f_rs the force on r from s (tension positive: a repulsive pair gives a positive pressure);
// for equal spheres this is Eqs. (17), (44), (45). Divided by V when reported.
#include <algorithm>
#include <array>
#include <vector>

namespace slurry {

enum Contribution { kContact = 0, kRepulsion = 1, kLubrication = 2, kPairContributions = 3 };

struct Tensor3 {
  std::array<double, 9> v{};
  double& operator()(int i, int j) { return v[3 * i + j]; }
  double operator()(int i, int j) const { return v[3 * i + j]; }
  Tensor3& operator+=(const Tensor3& o) {
    for (int k = 0; k < 9; ++k) v[k] += o.v[k];
    return *this;
  }
};

struct PairTally {
  std::array<Tensor3, kPairContributions> virial{};  // not yet divided by V
  long contacts = 0;                                 // pairs with h < delta_rs
  double max_overlap = 0;                            // relative to the smaller radius
  // Separation statistics of the repulsive pairs (Eq. 61): sum h |f^i| and sum |f^i|, and a
  // histogram of the surface gap h over [0, separation_range): counts and |f^i|-weights.
  static constexpr int kSeparationBins = 100;
  double hbar_num = 0, hbar_den = 0;
  double separation_range = 0;  // set by the caller; 0 = no histogram
  std::array<double, kSeparationBins> separation_count{}, separation_force{};

  // Optional z-profile of the shear virial d_z f_x by contribution, each pair counted in the
  // z-bin of its midpoint: bin_shear[b * kPairContributions + c]. Sized by the caller (bins > 0).
  int bins = 0;
  double bin_height = 1;
  std::vector<double> bin_shear;

  // Optional per-cell pair stress of all contributions (for the viscosity field of Eq. 47): the
  // virial d_i f_j of each pair in the cell of its midpoint, cell_virial[9 * cell + 3 i + j],
  // cells packed i fastest on a grid of cell_dims cells of cell_size (sized by the caller).
  std::array<int, 3> cell_dims{0, 0, 0};
  std::array<double, 3> cell_size{1, 1, 1};
  std::vector<double> cell_virial;

  void resize_cells(std::array<int, 3> dims, std::array<double, 3> size) {
    cell_dims = dims;
    cell_size = size;
    cell_virial.assign(9 * static_cast<std::size_t>(dims[0]) * dims[1] * dims[2], 0.0);
  }

  void resize_bins(int n, double height) {
    bins = n;
    bin_height = height;
    bin_shear.assign(static_cast<std::size_t>(n) * kPairContributions, 0.0);
  }

  PairTally& operator+=(const PairTally& o) {
    for (int c = 0; c < kPairContributions; ++c) virial[c] += o.virial[c];
    contacts += o.contacts;
    if (o.max_overlap > max_overlap) max_overlap = o.max_overlap;
    for (std::size_t k = 0; k < o.bin_shear.size() && k < bin_shear.size(); ++k) bin_shear[k] += o.bin_shear[k];
    for (std::size_t k = 0; k < o.cell_virial.size() && k < cell_virial.size(); ++k) cell_virial[k] += o.cell_virial[k];
    hbar_num += o.hbar_num;
    hbar_den += o.hbar_den;
    for (int k = 0; k < kSeparationBins; ++k) {
      separation_count[k] += o.separation_count[k];
      separation_force[k] += o.separation_force[k];
    }
    return *this;
  }

  // Every sum back to zero; the shapes (bins, cells, separation range) stay, nothing is allocated.
  void clear() {
    for (Tensor3& t : virial) t = Tensor3{};
    contacts = 0;
    max_overlap = 0;
    hbar_num = hbar_den = 0;
    separation_count.fill(0.0);
    separation_force.fill(0.0);
    std::fill(bin_shear.begin(), bin_shear.end(), 0.0);
    std::fill(cell_virial.begin(), cell_virial.end(), 0.0);
  }
};

}  // namespace slurry
