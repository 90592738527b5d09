// DEM validation cases of `slurry validate` (filled in below).
#include "slurry/app/validation.hpp"

namespace slurry {

std::vector<ValidationCase> dem_validation_cases() { return {}; }

}  // namespace slurry
