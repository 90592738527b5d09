// The fluid validation cases (src/slurry/app/validate_fluid.cpp) must pass and write their data.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "slurry/app/validation.hpp"

namespace slurry {
namespace {

TEST(FluidValidation, AllCasesPassAndWriteProfiles) {
  const auto out = std::filesystem::temp_directory_path() / "slurry_test_fluid_validation";
  std::filesystem::remove_all(out);
  const auto cases = fluid_validation_cases();
  ASSERT_EQ(cases.size(), 3u);
  for (const ValidationCase& c : cases) {
    const auto dir = out / c.name;
    std::filesystem::create_directories(dir);
    const auto results = c.run(dir);
    ASSERT_FALSE(results.empty()) << c.name;
    for (const ValidationResult& r : results) EXPECT_TRUE(r.passed) << r.name << ": " << r.metric << " = " << r.value
                                                                    << " (" << r.detail << ")";
    std::ifstream csv(dir / "profile.csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_EQ(header, "z,u_x") << c.name;
  }
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace slurry
