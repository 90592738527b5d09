#pragma once
// Every constant the pair and wall kernels need, per species pair and per species-wall, derived
// once from the case (Eqs. 32-35, Appendix A) so the hot loop only looks them up.
#include <array>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/interactions/lubrication.hpp"
#include "slurry/interactions/repulsion.hpp"
#include "slurry/particles/species.hpp"

namespace slurry {

struct PairConstants {
  double r_eff = 0, m_eff = 0;  // R*, m*
  double contact_gap = 0;       // delta_rs: the asperities touch at this surface gap
  double k_n = 0, gamma_n = 0, k_t = 0, friction = 0;
  bool repulsion = false;
  RepulsionParameters rep;
  bool lubrication = false;
  double lub_h_min = 0, lub_h_max = 0;  // regularisation and outer cut-off gaps
  double lub_damping = 0;               // leading squeeze coefficient at h_min, 6 pi eta R*^2 / h_min
  LubricationPairConstants lub_pair{};  // Eqs. (15)-(16) for this ordered species pair
  LubricationWallConstants lub_wall{};  // the sphere-wall limit (walls only)
  double reach = 0;                     // largest surface gap with a nonzero force
};

struct InteractionModel {
  std::vector<Species> species;
  // pair[r][s] for species r, s; wall[r] for species r against a flat wall.
  std::array<std::array<PairConstants, 2>, 2> pair{};
  std::array<PairConstants, 2> wall{};
  double max_pair_reach = 0;  // over species pairs, as a surface gap
  double viscosity = 0;

  const PairConstants& of(int r, int s) const { return pair[r][s]; }
};

// F0 of Eq. (35) for this case (from repulsion.force, or from the target rate ratio via Eq. 52).
double repulsive_force_at_contact(const Case& c);

InteractionModel make_interaction_model(const Case& c);

}  // namespace slurry
