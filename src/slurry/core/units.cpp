#include "slurry/core/units.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <string>

#include "slurry/core/error.hpp"

namespace slurry {
namespace {

struct UnitEntry {
  std::string_view name;
  Dimension dim;
  double factor;  // multiply to get SI
};

// Kept explicit (no general unit algebra): the set users write for this kind of case.
constexpr std::array kUnits = {
    UnitEntry{"m", Dimension::Length, 1.0},       UnitEntry{"mm", Dimension::Length, 1e-3},
    UnitEntry{"um", Dimension::Length, 1e-6},     UnitEntry{"µm", Dimension::Length, 1e-6},
    UnitEntry{"nm", Dimension::Length, 1e-9},     UnitEntry{"cm", Dimension::Length, 1e-2},
    UnitEntry{"s", Dimension::Time, 1.0},         UnitEntry{"ms", Dimension::Time, 1e-3},
    UnitEntry{"us", Dimension::Time, 1e-6},       UnitEntry{"ns", Dimension::Time, 1e-9},
    UnitEntry{"m/s", Dimension::Velocity, 1.0},   UnitEntry{"mm/s", Dimension::Velocity, 1e-3},
    UnitEntry{"um/s", Dimension::Velocity, 1e-6}, UnitEntry{"Pa s", Dimension::Viscosity, 1.0},
    UnitEntry{"Pa*s", Dimension::Viscosity, 1.0}, UnitEntry{"Pa.s", Dimension::Viscosity, 1.0},
    UnitEntry{"mPa s", Dimension::Viscosity, 1e-3}, UnitEntry{"mPa*s", Dimension::Viscosity, 1e-3},
    UnitEntry{"cP", Dimension::Viscosity, 1e-3},  UnitEntry{"kg/m^3", Dimension::Density, 1.0},
    UnitEntry{"kg/m3", Dimension::Density, 1.0},  UnitEntry{"g/cm^3", Dimension::Density, 1e3},
    UnitEntry{"Pa", Dimension::Pressure, 1.0},    UnitEntry{"kPa", Dimension::Pressure, 1e3},
    UnitEntry{"MPa", Dimension::Pressure, 1e6},   UnitEntry{"GPa", Dimension::Pressure, 1e9},
    UnitEntry{"N", Dimension::Force, 1.0},        UnitEntry{"mN", Dimension::Force, 1e-3},
    UnitEntry{"uN", Dimension::Force, 1e-6},      UnitEntry{"nN", Dimension::Force, 1e-9},
    UnitEntry{"pN", Dimension::Force, 1e-12},     UnitEntry{"1/s", Dimension::Rate, 1.0},
    UnitEntry{"s^-1", Dimension::Rate, 1.0},      UnitEntry{"Hz", Dimension::Rate, 1.0},
    UnitEntry{"m/s^2", Dimension::Acceleration, 1.0}, UnitEntry{"m/s2", Dimension::Acceleration, 1.0},
    UnitEntry{"kg", Dimension::Mass, 1.0},        UnitEntry{"g", Dimension::Mass, 1e-3},
};

std::string trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::string units_of(Dimension d) {
  std::string out;
  for (const auto& u : kUnits)
    if (u.dim == d) out += (out.empty() ? "" : ", ") + std::string(u.name);
  return out;
}

}  // namespace

const char* si_unit_name(Dimension d) {
  switch (d) {
    case Dimension::Dimensionless: return "";
    case Dimension::Length: return "m";
    case Dimension::Time: return "s";
    case Dimension::Velocity: return "m/s";
    case Dimension::Viscosity: return "Pa s";
    case Dimension::Density: return "kg/m^3";
    case Dimension::Pressure: return "Pa";
    case Dimension::Force: return "N";
    case Dimension::Rate: return "1/s";
    case Dimension::Acceleration: return "m/s^2";
    case Dimension::Mass: return "kg";
  }
  return "";
}

double parse_quantity(std::string_view text, Dimension d, const std::string& key) {
  const std::string s = trim(text);
  const std::string quoted = "\"" + std::string(text) + "\"";
  const std::string expect = d == Dimension::Dimensionless
                                 ? std::string("a plain number")
                                 : "a number in SI (" + std::string(si_unit_name(d)) +
                                       ") or a string \"<number> <unit>\" with unit one of " + units_of(d);
  if (s.empty()) throw InputError(key, quoted, "empty; expected " + expect);
  char* end = nullptr;
  const double value = std::strtod(s.c_str(), &end);
  if (end == s.c_str()) throw InputError(key, quoted, "no number could be read; expected " + expect);
  const std::string unit = trim(std::string_view(end));
  if (unit.empty()) return value;  // a bare number in a string is taken as SI
  for (const auto& u : kUnits)
    if (u.name == unit) {
      if (u.dim != d) throw InputError(key, quoted, "unit '" + unit + "' has the wrong dimension; expected " + expect);
      return value * u.factor;
    }
  throw InputError(key, quoted, "unknown unit '" + unit + "'; expected " + expect);
}

}  // namespace slurry
