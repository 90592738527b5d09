#pragma once
// Quantities with units in case files: "5 um", "2.5 nm", "0.5 m/s", "1e-3 Pa s", "500 1/s".
// Everything inside slurry is SI; a string is converted once, at parse time.
#include <string>
#include <string_view>

namespace slurry {

enum class Dimension { Dimensionless, Length, Time, Velocity, Viscosity, Density, Pressure,
                       Force, Rate, Acceleration, Mass };

const char* si_unit_name(Dimension d);

// Parses "<number> [unit]" and returns the value in SI. Throws InputError naming `key` when
// the number or the unit cannot be read, or the unit is not of dimension `d`.
double parse_quantity(std::string_view text, Dimension d, const std::string& key);

}  // namespace slurry
