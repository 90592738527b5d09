#pragma once
// A TOML value as the text of an error message (strings quoted, arrays inline, tables as
// "{table}"), so that every InputError shows the value the user wrote.
#include <string>
#include <toml++/toml.h>

namespace slurry {
std::string describe(const toml::node& n);  // core/case_schema.cpp
}
