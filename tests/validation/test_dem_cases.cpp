// The DEM and shear-cell cases of `slurry validate` (collision, lees_edwards, dilute) pass.
#include <gtest/gtest.h>

#include <filesystem>

#include "slurry/app/validation.hpp"

using namespace slurry;

TEST(DemValidation, AllCasesPass) {
  const auto out = std::filesystem::temp_directory_path() / "slurry_validate_dem";
  for (const auto& c : dem_validation_cases()) {
    if (c.long_only) continue;
    const auto dir = out / c.name;
    std::filesystem::create_directories(dir);
    for (const auto& r : c.run(dir)) {
      EXPECT_TRUE(r.passed) << r.name << ": " << r.metric << " = " << r.value << ", expected " << r.expected
                            << " +- " << r.tolerance << " " << r.detail;
    }
    bool wrote = false;
    for (const auto& f : std::filesystem::recursive_directory_iterator(dir)) wrote |= f.path().filename() == "result.json";
    EXPECT_TRUE(wrote) << c.name << " wrote no result.json";
  }
}
