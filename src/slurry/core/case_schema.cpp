// The case schema: each key declared once (section, key, unit, default, meaning), used to read
// case files and --set overrides, to write the resolved case.toml and the README key table.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <toml++/toml.h>

#include "slurry/core/case.hpp"
#include "slurry/core/toml_describe.hpp"
#include "slurry/core/error.hpp"
#include "slurry/core/units.hpp"

namespace slurry {
std::string describe(const toml::node& n) {
  std::ostringstream os;
  if (n.is_string()) os << '"' << *n.value<std::string>() << '"';
  else if (n.is_array()) os << *n.as_array();
  else if (n.is_table()) os << "{table}";
  else n.visit([&os](const auto& v) {
    if constexpr (toml::is_value<decltype(v)>) os << v;
  });
  return os.str();
}

namespace {

using Setter = std::function<void(Case&, const toml::node&, const std::string&)>;
using Getter = std::function<std::string(const Case&)>;

struct Param {
  std::string section, key, unit, allowed, doc;
  Setter set;
  Getter get;
};


std::string num(double v) {
  if (v == 0) return "0.0";
  std::string s = fmt::format("{:.17g}", v);
  // Keep TOML floats recognisable as floats.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

double read_number(const toml::node& n, Dimension d, const std::string& key) {
  if (auto v = n.value<double>(); v && (n.is_floating_point() || n.is_integer())) return *v;
  if (n.is_string()) return parse_quantity(*n.value<std::string>(), d, key);
  throw InputError(key, describe(n), std::string("wrong type; expected a number") +
                                         (d == Dimension::Dimensionless ? "" : " or a string with a unit"));
}

// Numbers where a keyword stands for "derive it": returns `keyword_value` for the keyword.
double read_number_or(const toml::node& n, Dimension d, const std::string& key, const std::string& keyword,
                      double keyword_value) {
  if (n.is_string() && *n.value<std::string>() == keyword) return keyword_value;
  try {
    return read_number(n, d, key);
  } catch (const InputError& e) {
    throw InputError(key, describe(n), e.allowed() + ", or \"" + keyword + "\"");
  }
}

std::vector<double> read_list(const toml::node& n, Dimension d, const std::string& key) {
  const auto* arr = n.as_array();
  if (!arr) throw InputError(key, describe(n), "wrong type; expected a list like [1.0, 2.0]");
  std::vector<double> out;
  for (size_t i = 0; i < arr->size(); ++i) out.push_back(read_number(*arr->get(i), d, fmt::format("{}[{}]", key, i)));
  return out;
}

bool read_bool(const toml::node& n, const std::string& key) {
  if (auto v = n.value<bool>(); v && n.is_boolean()) return *v;
  throw InputError(key, describe(n), "wrong type; expected true or false");
}

std::string read_string(const toml::node& n, const std::string& key, const std::vector<std::string>& choices = {}) {
  if (!n.is_string()) throw InputError(key, describe(n), "wrong type; expected a string");
  std::string s = *n.value<std::string>();
  if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
    throw InputError(key, "\"" + s + "\"", "expected one of " + list);
  }
  return s;
}

long long read_integer(const toml::node& n, const std::string& key) {
  if (n.is_integer()) return *n.value<long long>();
  if (n.is_floating_point()) {
    double v = *n.value<double>();
    if (std::floor(v) == v && std::abs(v) < 9e15) return static_cast<long long>(v);
  }
  throw InputError(key, describe(n), "wrong type; expected an integer");
}

std::string list_str(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}
std::string vec_str(const Vec3& v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }
std::string quote(const std::string& s) { return "\"" + s + "\""; }
std::string boolstr(bool b) { return b ? "true" : "false"; }

Vec3 read_vec3(const toml::node& n, Dimension d, const std::string& key) {
  auto v = read_list(n, d, key);
  if (v.size() != 3) throw InputError(key, describe(n), "expected a list of 3 numbers [x, y, z]");
  return {v[0], v[1], v[2]};
}

// Shorthands for the table below.
// A plain number (or a string with a unit) stored in the Case member `m`.
Param number(std::string sec, std::string key, Dimension d, std::string allowed, std::string doc,
             double Case::*section_unused, double* (*member)(Case&)) {
  (void)section_unused;
  Param p{sec, key, si_unit_name(d), std::move(allowed), std::move(doc), {}, {}};
  p.set = [member, d](Case& c, const toml::node& n, const std::string& k) { *member(c) = read_number(n, d, k); };
  p.get = [member](const Case& c) { Case copy = c; return num(*member(copy)); };
  return p;
}

#define NUM(sec, key, dim, allowed, doc, m) \
  number(sec, key, Dimension::dim, allowed, doc, nullptr, [](Case& c) { return &c.m; })

const std::vector<Param>& schema() {
  static const std::vector<Param> params = [] {
    std::vector<Param> p;
    // [run]
    p.push_back({"run", "name", "", "any text", "name of the run, written into summary.json",
                 [](Case& c, const toml::node& n, const std::string& k) { c.run.name = read_string(n, k); },
                 [](const Case& c) { return quote(c.run.name); }});
    p.push_back({"run", "seed", "", "integer >= 0", "seed of the random packing",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   auto v = read_integer(n, k);
                   if (v < 0) throw InputError(k, std::to_string(v), "expected an integer >= 0");
                   c.run.seed = static_cast<std::uint64_t>(v);
                 },
                 [](const Case& c) { return std::to_string(c.run.seed); }});
    p.push_back(NUM("run", "strain", Dimensionless, "> 0", "total strain gamma-dot t to simulate", run.strain));
    p.push_back(NUM("run", "average_from", Dimensionless, "0 <= x < strain",
                    "strain from which averages are taken (paper: 20 of 50)", run.average_from));
    p.push_back({"run", "output", "", "a folder path", "output folder (--out overrides)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.run.output = read_string(n, k); },
                 [](const Case& c) { return quote(c.run.output); }});
    p.push_back({"run", "packing", "", "\"generate\" or a file path",
                 "initial configuration: generated from the seed, or read from a file (x y z radius species per line, SI)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.run.packing = read_string(n, k); },
                 [](const Case& c) { return quote(c.run.packing); }});
    // [domain]
    p.push_back({"domain", "boundary", "", "\"walls\" or \"lees-edwards\"",
                 "walls at z = 0 (fixed) and z = Lz (moving in x), or a fully periodic Lees-Edwards box",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.domain.boundary = read_string(n, k, {"walls", "lees-edwards"});
                 },
                 [](const Case& c) { return quote(c.domain.boundary); }});
    p.push_back({"domain", "size", "m", "3 lengths > 0", "box [Lx, Ly, Lz]; x flow, y vorticity, z gradient",
                 [](Case& c, const toml::node& n, const std::string& k) { c.domain.size = read_vec3(n, Dimension::Length, k); },
                 [](const Case& c) { return vec_str(c.domain.size); }});
    p.push_back({"domain", "cells", "", "3 integers >= 1", "fluid grid [nx, ny, nz] (also the profile bins in z)",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   const auto* arr = n.as_array();
                   if (!arr || arr->size() != 3) throw InputError(k, describe(n), "expected a list of 3 integers [nx, ny, nz]");
                   for (int i = 0; i < 3; ++i) {
                     auto v = read_integer(*arr->get(i), fmt::format("{}[{}]", k, i));
                     if (v < 1 || v > 100000) throw InputError(fmt::format("{}[{}]", k, i), std::to_string(v), "expected an integer from 1 to 100000");
                     c.domain.cells[i] = static_cast<int>(v);
                   }
                 },
                 [](const Case& c) { return fmt::format("[{}, {}, {}]", c.domain.cells[0], c.domain.cells[1], c.domain.cells[2]); }});
    p.push_back({"domain", "wall_velocity", "m/s", "> 0", "x-velocity of the top wall; the nominal shear rate is wall_velocity/Lz",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.domain.wall_velocity = read_number(n, Dimension::Velocity, k);
                   c.domain.shear_rate = 0;
                 },
                 [](const Case& c) { return num(c.top_wall_velocity()); }});
    p.push_back({"domain", "shear_rate", "1/s", "> 0", "nominal shear rate (instead of wall_velocity)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.domain.shear_rate = read_number(n, Dimension::Rate, k); },
                 [](const Case& c) { return num(c.nominal_shear_rate()); }});
    p.push_back({"domain", "decomposition", "", "\"auto\" or 3 integers >= 1",
                 "MPI runs: bricks [px, py, pz] of the domain decomposition (px py pz = ranks); \"auto\": the least "
                 "interface area (z-slabs for the shear cell; docs/mpi.md)",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   if (n.is_string()) {
                     read_string(n, k, {"auto"});
                     c.domain.decomposition = {0, 0, 0};
                     return;
                   }
                   const auto* arr = n.as_array();
                   if (!arr || arr->size() != 3)
                     throw InputError(k, describe(n), "expected \"auto\" or a list of 3 integers [px, py, pz]");
                   for (int i = 0; i < 3; ++i) {
                     auto v = read_integer(*arr->get(i), fmt::format("{}[{}]", k, i));
                     if (v < 1 || v > 100000) throw InputError(fmt::format("{}[{}]", k, i), std::to_string(v), "expected an integer from 1 to 100000");
                     c.domain.decomposition[i] = static_cast<int>(v);
                   }
                 },
                 [](const Case& c) {
                   const auto& d = c.domain.decomposition;
                   return d[0] == 0 ? quote("auto") : fmt::format("[{}, {}, {}]", d[0], d[1], d[2]);
                 }});
    // [fluid]
    p.push_back({"fluid", "model", "", "\"resolved\", \"prescribed\" or \"none\"",
                 "fluid velocity: solved (VANS, Eqs. 1-2, two-way coupled: the paper's model), the ideal simple shear u = gamma-dot z e_x, or no fluid (dry granular)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.fluid.model = read_string(n, k, {"prescribed", "resolved", "none"}); },
                 [](const Case& c) { return quote(c.fluid.model); }});
    p.push_back({"fluid", "partition", "", "\"auto\", \"whole\", \"bricks\" or \"z-slabs\"",
                 "MPI runs: the resolved grid whole on every rank, cut into bricks like the particles' "
                 "domain.decomposition or into z-slabs (one per rank, halo exchange, distributed solves), or "
                 "\"auto\": like the particles from 4096 cells per rank (docs/mpi.md)",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.fluid.partition = read_string(n, k, {"auto", "whole", "bricks", "z-slabs"});
                 },
                 [](const Case& c) { return quote(c.fluid.partition); }});
    p.push_back({"fluid", "drag", "", "\"di-felice\" or \"stokes\"",
                 "drag law of the prescribed flow: Di Felice's hindered drag (Eqs. 20-23, the paper's), or Stokes' "
                 "6 pi eta_e a (u(z) - v) per particle without a void-fraction factor (for comparisons; not with "
                 "fluid.model = \"resolved\")",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.fluid.drag = read_string(n, k, {"di-felice", "stokes"});
                 },
                 [](const Case& c) { return quote(c.fluid.drag); }});
    p.push_back(NUM("fluid", "viscosity", Viscosity, "> 0", "ambient fluid viscosity eta_e", fluid.viscosity));
    p.push_back(NUM("fluid", "density", Density, "> 0", "fluid density rho_e", fluid.density));
    p.push_back(NUM("fluid", "time_step", Time, "> 0, >= particles.time_step", "CFD time step dt_CFD (coupling interval = dt_CFD/dt_DEM)", fluid.time_step));
    p.push_back({"fluid", "gravity", "m/s^2", "3 numbers", "gravitational acceleration g",
                 [](Case& c, const toml::node& n, const std::string& k) { c.fluid.gravity = read_vec3(n, Dimension::Acceleration, k); },
                 [](const Case& c) { return vec_str(c.fluid.gravity); }});
    p.push_back(NUM("fluid", "bg_D", Dimensionless, ">= 0", "Batchelor-Green coefficient D of Eq. (42)", fluid.bg_D));
    p.push_back(NUM("fluid", "bg_F", Dimensionless, ">= 0", "Batchelor-Green coefficient F of Eq. (42)", fluid.bg_F));
    p.push_back({"fluid", "stokes_torque", "", "true/false", "Stokes torque of Eq. (25) (off in the paper)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.fluid.stokes_torque = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.fluid.stokes_torque); }});
    p.push_back({"fluid", "void_fraction_relaxation", "", "integer 1..1000",
                 "resolved fluid: couplings over which a change of the divided void fraction is applied (1 = none, as in the paper; see docs/physics.md)",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   auto v = read_integer(n, k);
                   if (v < 1 || v > 1000) throw InputError(k, std::to_string(v), "expected an integer from 1 to 1000");
                   c.fluid.void_fraction_relaxation = static_cast<int>(v);
                 },
                 [](const Case& c) { return std::to_string(c.fluid.void_fraction_relaxation); }});
    // [particles]
    p.push_back(NUM("particles", "volume_fraction", Dimensionless, "0 < phi < 0.74", "solid volume fraction phi of the box", particles.volume_fraction));
    p.push_back({"particles", "radii", "m", "1 or 2 lengths > 0", "radius of each species, e.g. [\"5 um\", \"7 um\"]",
                 [](Case& c, const toml::node& n, const std::string& k) { c.particles.radii = read_list(n, Dimension::Length, k); },
                 [](const Case& c) { return list_str(c.particles.radii); }});
    p.push_back({"particles", "volume_shares", "", "one per species, > 0, sum 1", "share of the solid volume of each species",
                 [](Case& c, const toml::node& n, const std::string& k) { c.particles.volume_shares = read_list(n, Dimension::Dimensionless, k); },
                 [](const Case& c) { return list_str(c.particles.volume_shares); }});
    p.push_back({"particles", "asperities", "m", "one per species, >= 0, < 0.1 radius",
                 "asperity half-width delta_r/2 of each species; a pair touches at gap delta_rs = sum of both",
                 [](Case& c, const toml::node& n, const std::string& k) { c.particles.asperities = read_list(n, Dimension::Length, k); },
                 [](const Case& c) { return list_str(c.particles.asperities); }});
    p.push_back(NUM("particles", "density", Density, "> 0", "particle density rho_p", particles.density));
    p.push_back(NUM("particles", "youngs_modulus", Pressure, "> 0", "Young's modulus Y (Eqs. 32, 34)", particles.youngs_modulus));
    p.push_back(NUM("particles", "poisson_ratio", Dimensionless, "-1 < nu < 0.5", "Poisson ratio nu (Eq. 34)", particles.poisson_ratio));
    p.push_back(NUM("particles", "restitution", Dimensionless, "0 < e <= 1", "coefficient of restitution e (Eq. 33)", particles.restitution));
    p.push_back(NUM("particles", "characteristic_velocity", Velocity, "> 0", "v_ch of Eq. (32), sets the stiffness", particles.characteristic_velocity));
    p.push_back(NUM("particles", "friction", Dimensionless, ">= 0", "Coulomb friction coefficient mu (particles and walls)", particles.friction));
    p.push_back({"particles", "time_step", "s", "> 0 and below the critical step, or \"auto\"",
                 "DEM time step; \"auto\" = 0.5 of the smallest critical step of Eq. (A19)",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.particles.time_step = read_number_or(n, Dimension::Time, k, "auto", 0.0);
                 },
                 [](const Case& c) { return c.particles.time_step > 0 ? num(c.particles.time_step) : quote("auto"); }});
    p.push_back({"particles", "skin", "m", "> 0 or \"auto\"", "neighbour-list skin; \"auto\" = 0.1 of the smallest radius",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.particles.skin = read_number_or(n, Dimension::Length, k, "auto", 0.0);
                 },
                 [](const Case& c) { return c.particles.skin > 0 ? num(c.particles.skin) : quote("auto"); }});
    // [repulsion]
    p.push_back({"repulsion", "enabled", "", "true/false", "electrostatic repulsion of Eq. (35)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.repulsion.enabled = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.repulsion.enabled); }});
    p.push_back(NUM("repulsion", "debye_length", Length, "> 0", "Debye length lambda_D (the kappa^-1 of Eq. 35)", repulsion.debye_length));
    p.push_back({"repulsion", "force", "N", "> 0", "F0, the repulsive force at contact (or give rate_ratio)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.repulsion.force = read_number(n, Dimension::Force, k); c.repulsion.rate_ratio = 0; },
                 [](const Case& c) { return num(c.repulsion.force); }});
    p.push_back({"repulsion", "rate_ratio", "", "> 0", "target gamma-dot/gamma-dot* (Eq. 52); sets F0",
                 [](Case& c, const toml::node& n, const std::string& k) { c.repulsion.rate_ratio = read_number(n, Dimension::Dimensionless, k); c.repulsion.force = 0; },
                 [](const Case& c) { return num(c.repulsion.rate_ratio); }});
    p.push_back(NUM("repulsion", "tolerance", Dimensionless, "0 < x < 1", "cut the force where it falls below tolerance*F0", repulsion.tolerance));
    p.push_back({"repulsion", "walls", "", "true/false", "also repel from the walls (not in the paper)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.repulsion.walls = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.repulsion.walls); }});
    // [lubrication]
    p.push_back({"lubrication", "enabled", "", "true/false", "pairwise lubrication of Eqs. (15)-(16)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.lubrication.enabled = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.lubrication.enabled); }});
    p.push_back({"lubrication", "inner_cutoff", "", "0 < x < outer_cutoff, or \"asperity\"",
                 "regularisation gap h_min as h/mean radius; \"asperity\" = the pair's delta_rs",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.lubrication.inner_cutoff = read_number_or(n, Dimension::Dimensionless, k, "asperity", -1.0);
                 },
                 [](const Case& c) { return c.lubrication.inner_cutoff > 0 ? num(c.lubrication.inner_cutoff) : quote("asperity"); }});
    p.push_back(NUM("lubrication", "outer_cutoff", Dimensionless, "> inner_cutoff, <= 1", "gap h_max beyond which lubrication is off, as h/mean radius", lubrication.outer_cutoff));
    p.push_back({"lubrication", "walls", "", "true/false", "sphere-wall lubrication at both walls",
                 [](Case& c, const toml::node& n, const std::string& k) { c.lubrication.walls = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.lubrication.walls); }});
    p.push_back({"lubrication", "wall_inner_cutoff", "", "0 < x < outer_cutoff, or \"auto\"",
                 "sphere-wall regularisation gap as h/a; \"auto\": see docs/physics.md",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.lubrication.wall_inner_cutoff = read_number_or(n, Dimension::Dimensionless, k, "auto", -1.0);
                 },
                 [](const Case& c) { return c.lubrication.wall_inner_cutoff > 0 ? num(c.lubrication.wall_inner_cutoff) : quote("auto"); }});
    p.push_back({"lubrication", "frame", "", "\"particles\" or \"flow\"",
                 "velocities in Eqs. (15)-(16): the particles' own (paper) or relative to the flow (prescribed: the undisturbed shear; resolved: the fluid at each centre)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.lubrication.frame = read_string(n, k, {"particles", "flow"}); },
                 [](const Case& c) { return quote(c.lubrication.frame); }});
    // [output]
    p.push_back(NUM("output", "every", Dimensionless, "> 0", "strain between samples of the stress (timeseries.csv rows)", output.every));
    p.push_back({"output", "vtk", "", "true/false", "write ParaView files into vtk/",
                 [](Case& c, const toml::node& n, const std::string& k) { c.output.vtk = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.output.vtk); }});
    p.push_back(NUM("output", "vtk_every", Dimensionless, "> 0", "strain between VTK frames", output.vtk_every));
    p.push_back({"output", "profiles", "", "true/false", "write z-profiles (profiles.csv)",
                 [](Case& c, const toml::node& n, const std::string& k) { c.output.profiles = read_bool(n, k); },
                 [](const Case& c) { return boolstr(c.output.profiles); }});
    p.push_back({"output", "profile_bins", "", "integer >= 0", "z-bins of profiles.csv; 0 = the grid's z-cells",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   auto v = read_integer(n, k);
                   if (v < 0 || v > 100000) throw InputError(k, std::to_string(v), "expected an integer from 0 to 100000");
                   c.output.profile_bins = static_cast<int>(v);
                 },
                 [](const Case& c) { return std::to_string(c.output.profile_bins); }});
    p.push_back({"output", "profile_snapshots", "", "list of strains > 0",
                 "resolved fluid: strains at which instantaneous layer profiles are written (profiles_strain_S.csv, Fig. 2)",
                 [](Case& c, const toml::node& n, const std::string& k) {
                   c.output.profile_snapshots = read_list(n, Dimension::Dimensionless, k);
                   for (std::size_t i = 0; i < c.output.profile_snapshots.size(); ++i)
                     if (!(c.output.profile_snapshots[i] > 0) || !std::isfinite(c.output.profile_snapshots[i]))
                       throw InputError(fmt::format("{}[{}]", k, i), num(c.output.profile_snapshots[i]), "expected a strain > 0");
                   std::sort(c.output.profile_snapshots.begin(), c.output.profile_snapshots.end());
                 },
                 [](const Case& c) { return list_str(c.output.profile_snapshots); }});
    p.push_back(NUM("output", "checkpoint_every", Dimensionless, ">= 0", "strain between checkpoints (checkpoint.h5, for --restart); 0 = only at the end and on SIGINT/SIGTERM", output.checkpoint_every));
    return p;
  }();
  return params;
}

const Param* find_param(const std::string& section, const std::string& key) {
  for (const auto& p : schema())
    if (p.section == section && p.key == key) return &p;
  return nullptr;
}

std::string known_keys(const std::string& section) {
  std::string s;
  for (const auto& p : schema())
    if (p.section == section) s += (s.empty() ? "" : ", ") + p.key;
  return s;
}

std::string known_sections() {
  std::string s;
  std::string last;
  for (const auto& p : schema())
    if (p.section != last) { s += (s.empty() ? "[" : ", [") + p.section + "]"; last = p.section; }
  return s;
}

void apply_param(Case& c, const std::string& section, const std::string& key, const toml::node& n) {
  const std::string full = section + "." + key;
  if (!find_param(section, "") && known_keys(section).empty())
    throw InputError(full, describe(n), "unknown section [" + section + "]; known sections: " + known_sections());
  const Param* p = find_param(section, key);
  if (!p) throw InputError(full, describe(n), "unknown key; keys of [" + section + "]: " + known_keys(section));
  p->set(c, n, full);
}

void apply_table(Case& c, const toml::table& root) {
  for (const auto& [sec_key, sec_node] : root) {
    const std::string section(sec_key.str());
    const auto* sec = sec_node.as_table();
    if (!sec) {
      throw InputError(section, describe(sec_node),
                       "a top-level key is not allowed; put keys in sections: " + known_sections());
    }
    for (const auto& [key, node] : *sec) apply_param(c, section, std::string(key.str()), node);
  }
}

}  // namespace

Case apply_overrides(Case c, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos)
      throw InputError("--set", o, "expected section.key=value, e.g. --set particles.friction=0");
    const std::string path = o.substr(0, eq), value = o.substr(eq + 1);
    const auto dot = path.find('.');
    if (dot == std::string::npos)
      throw InputError("--set " + path, value, "expected section.key=value, e.g. --set particles.friction=0");
    toml::table t;
    try {
      t = toml::parse("v = " + value);
    } catch (const toml::parse_error&) {
      t = toml::table{{"v", value}};  // a bare word is a string: --set fluid.model=resolved
    }
    apply_param(c, path.substr(0, dot), path.substr(dot + 1), *t.get("v"));
  }
  validate_case(c);
  return c;
}

Case load_case(const std::optional<std::string>& path, const std::vector<std::string>& overrides) {
  Case c = default_case();
  if (path) {
    toml::table root;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*path, ec))
      throw InputError("case", "\"" + *path + "\"", "no such case file; expected the path of a TOML case file");
    try {
      root = toml::parse_file(*path);
    } catch (const toml::parse_error& e) {
      const auto& src = e.source();
      throw InputError(*path, fmt::format("line {}, column {}", src.begin.line, src.begin.column),
                       std::string("not valid TOML: ") + std::string(e.description()));
    }
    // A case file starts from the paper's Table I values, not from the small demo case.
    c = Case{};
    apply_table(c, root);
  }
  return apply_overrides(std::move(c), overrides);
}

std::string to_toml(const Case& c) {
  std::string out = "# slurry case, fully resolved (defaults filled in, SI units)\n";
  std::string last;
  for (const auto& p : schema()) {
    if (p.section != last) {
      out += (last.empty() ? "\n[" : "\n[") + p.section + "]\n";
      last = p.section;
    }
    // Mutually exclusive pairs: write the one that is in force.
    if (p.section == "domain" && p.key == "shear_rate" && c.domain.shear_rate <= 0) continue;
    if (p.section == "domain" && p.key == "wall_velocity" && c.domain.shear_rate > 0) continue;
    if (p.section == "repulsion" && p.key == "force" && c.repulsion.force <= 0) continue;
    if (p.section == "repulsion" && p.key == "rate_ratio" && c.repulsion.rate_ratio <= 0) continue;
    out += p.key + " = " + p.get(c) + "\n";
  }
  return out;
}

std::string key_reference_markdown() {
  std::string out = "| key | unit | default (Table I) | allowed | meaning |\n|---|---|---|---|---|\n";
  const Case d{};
  for (const auto& p : schema()) {
    std::string def = p.get(d);
    if (p.section == "repulsion" && (p.key == "force" || p.key == "rate_ratio")) def = "-";
    if (p.section == "domain" && p.key == "shear_rate") def = "-";
    out += fmt::format("| `{}.{}` | {} | `{}` | {} | {} |\n", p.section, p.key, p.unit.empty() ? "-" : p.unit, def,
                       p.allowed, p.doc);
  }
  return out;
}

}  // namespace slurry
