// `slurry validate [NAME...] [--long] [--out DIR]`: built-in validation cases as a pass/fail table.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "slurry/app/commands.hpp"
#include "slurry/app/validation.hpp"
#include "slurry/core/error.hpp"
#include "slurry/io/atomic_file.hpp"

namespace slurry {

void write_result_json(const std::filesystem::path& dir, const ValidationResult& r) {
  nlohmann::json j{{"name", r.name},           {"passed", r.passed},       {"metric", r.metric},
                   {"value", r.value},         {"expected", r.expected},   {"tolerance", r.tolerance},
                   {"detail", r.detail}};
  write_file_atomically(dir / "result.json", j.dump(2) + "\n");
}

void add_validate_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> names;
    bool long_mode = false, list = false;
    std::string out = "out/validate";
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("validate", "built-in validation cases against analytical or published results");
  cmd->add_option("names", o->names, "cases to run (default: all short ones)");
  cmd->add_flag("--long", o->long_mode, "include the long cases");
  cmd->add_flag("--list", o->list, "list the cases");
  cmd->add_option("--out", o->out, "output folder (default out/validate)");
  cmd->callback([o] {
    std::vector<ValidationCase> all = dem_validation_cases();
    for (auto& c : fluid_validation_cases()) all.push_back(std::move(c));
    for (auto& c : campaign_validation_cases()) all.push_back(std::move(c));
    if (o->list) {
      for (const auto& c : all) std::cout << fmt::format("{:<18} {}{}\n", c.name, c.description, c.long_only ? " (--long)" : "");
      return;
    }
    std::vector<const ValidationCase*> chosen;
    for (const auto& n : o->names) {
      const ValidationCase* f = nullptr;
      for (const auto& c : all)
        if (c.name == n) f = &c;
      if (!f) {
        std::string names;
        for (const auto& c : all) names += (names.empty() ? "" : ", ") + c.name;
        throw InputError("validate", n, "unknown case; known: " + names);
      }
      chosen.push_back(f);
    }
    if (chosen.empty())
      for (const auto& c : all)
        if (!c.long_only || o->long_mode) chosen.push_back(&c);
    int failed = 0, passed = 0;
    std::cout << fmt::format("{:<28} {:<6} {:<14} {:<14} {:<11} {}\n", "case", "result", "value", "expected", "tolerance",
                             "metric");
    for (const auto* c : chosen) {
      const auto dir = std::filesystem::path(o->out) / c->name;
      std::filesystem::create_directories(dir);
      for (const auto& r : c->run(dir)) {
        (r.passed ? passed : failed)++;
        std::cout << fmt::format("{:<28} {:<6} {:<14.6g} {:<14.6g} {:<11.3g} {}{}\n", r.name, r.passed ? "PASS" : "FAIL",
                                 r.value, r.expected, r.tolerance, r.metric, r.detail.empty() ? "" : "  [" + r.detail + "]");
      }
    }
    std::cout << fmt::format("{} passed, {} failed\n", passed, failed);
    if (failed) throw RuntimeFailure(fmt::format("{} validation result(s) failed", failed));
  });
}

}  // namespace slurry

