#pragma once
// The typed, validated case: what a case file (TOML) and --set overrides resolve to.
// Every key, its unit, default and allowed range is declared once, in case_schema.cpp; that
// table also writes the resolved case.toml and the README's key reference (`slurry keys`).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "slurry/core/vec3.hpp"

namespace slurry {

struct Case {
  struct Run {
    std::string name = "default";
    std::uint64_t seed = 1;
    double strain = 50.0;        // total strain (gamma-dot t)
    double average_from = 20.0;  // strain at which time averaging starts (paper: last 30 of 50)
    std::string output = "out/run";
    std::string packing = "generate";  // "generate" or a path to a packing file (x y z radius species)
  } run;
  struct Domain {
    std::string boundary = "walls";  // "walls" (z-walls, top moving) or "lees-edwards"
    Vec3 size{0.23e-3, 0.23e-3, 1e-3};
    std::array<int, 3> cells{7, 7, 33};
    double wall_velocity = 0.5;  // m/s; the nominal shear rate is wall_velocity / Lz
    double shear_rate = 0.0;     // 1/s; alternative to wall_velocity (0 = not given)
    // Distributed runs: bricks [px, py, pz] of the domain decomposition, px py pz = ranks;
    // {0, 0, 0} = "auto" (chosen from the rank count and the box; docs/mpi.md).
    std::array<int, 3> decomposition{0, 0, 0};
  } domain;
  struct Fluid {
    std::string model = "resolved";  // "resolved" (VANS, the paper's model), "prescribed" (ideal simple shear) or "none"
    // Distributed runs: the resolved grid whole on every rank ("whole"), cut into bricks like the
    // particles' domain.decomposition ("bricks") or into z-slabs ("z-slabs"), or "auto" (like the
    // particles from kAutoPartitionCellsPerRank cells per rank; docs/mpi.md).
    std::string partition = "auto";
    // Drag law of the prescribed flow: "di-felice" (Eqs. 20-23, the paper's) or "stokes"
    // (beta = 6 pi eta a per particle, no void-fraction factor: the drag of the LAMMPS twin).
    std::string drag = "di-felice";
    double viscosity = 1e-3;
    double density = 1e3;
    double time_step = 1e-7;
    Vec3 gravity{0, 0, 0};
    double bg_D = 2.5;  // Eq. (42)
    double bg_F = 7.6;  // Eq. (42)
    bool stokes_torque = false;  // Eq. (25), off as in the paper
    int void_fraction_relaxation = 10;  // couplings over which void-fraction changes are applied
  } fluid;
  struct Particles {
    double volume_fraction = 0.55;
    std::vector<double> radii{5e-6, 7e-6};
    std::vector<double> volume_shares{0.5, 0.5};
    std::vector<double> asperities{2.5e-9, 3.5e-9};  // asperity half-widths delta_r/2, per species
    double density = 1e3;
    double youngs_modulus = 3e8;
    double poisson_ratio = 0.3;
    double restitution = 0.9;
    double characteristic_velocity = 100.0;
    double friction = 1.0;
    double time_step = 1e-8;  // 0 = "auto"
    double skin = 0.0;        // neighbour-list skin; 0 = "auto" (0.1 of the smallest radius)
  } particles;
  struct Repulsion {
    bool enabled = false;
    double debye_length = 25e-9;
    double force = 0.0;        // F0 (N); alternative to rate_ratio
    double rate_ratio = 0.0;   // gamma-dot / gamma-dot* (Eq. 52); alternative to force
    double tolerance = 1e-4;   // truncation where F/F0 falls below this
    bool walls = false;        // the paper applies Eq. (35) between particles only
  } repulsion;
  struct Lubrication {
    bool enabled = false;
    // Gaps as xi = h / mean radius of the pair (Jeffrey's dimensionless gap); negative
    // inner_cutoff means "asperity": h_min = delta_rs, the pair's asperity sum.
    double inner_cutoff = -1.0;
    double outer_cutoff = 0.05;
    bool walls = true;
    double wall_inner_cutoff = -1.0;  // xi = h / a for the wall; negative: see docs/physics.md
    // Velocities Eqs. (15)-(16) act on: "particles" (the paper's u_s - u_r, omega_r, omega_s) or
    // "flow" (relative to the undisturbed flow; measured to give a negative lubrication
    // stress, see docs/physics.md "Deviations and choices").
    std::string frame = "particles";
  } lubrication;
  struct Output {
    double every = 0.05;          // strain between timeseries samples
    bool vtk = false;
    double vtk_every = 1.0;       // strain between VTK frames
    bool profiles = true;
    int profile_bins = 0;         // 0 = the fluid grid's z-cells
    double checkpoint_every = 1.0;  // strain between checkpoints; 0 = only at the end (and on a signal)
    std::vector<double> profile_snapshots;  // strains of instantaneous profiles_strain_S.csv (resolved)
  } output;

  double nominal_shear_rate() const {
    return domain.shear_rate > 0 ? domain.shear_rate : domain.wall_velocity / domain.size.z;
  }
  double top_wall_velocity() const { return nominal_shear_rate() * domain.size.z; }
  bool lees_edwards() const { return domain.boundary == "lees-edwards"; }
  int n_species() const { return static_cast<int>(particles.radii.size()); }
};

// The built-in default case: small, about a minute on 2 cores.
Case default_case();

// Loads a case file onto the defaults, applies "key=value" overrides, validates everything.
// Throws InputError (exit status 2) naming the key, the value and what is allowed.
Case load_case(const std::optional<std::string>& path, const std::vector<std::string>& overrides);
Case apply_overrides(Case c, const std::vector<std::string>& overrides);

// Checks ranges and combinations; throws InputError.
void validate_case(const Case& c);

// The fully resolved case as TOML text (every key, defaults filled in).
std::string to_toml(const Case& c);

// Markdown table of every key: section, key, unit, default, allowed, meaning.
std::string key_reference_markdown();

}  // namespace slurry
