#pragma once
// The sub-commands of the `slurry` executable, one file each.
#include <CLI/CLI.hpp>

namespace slurry {

void add_run_command(CLI::App& app);
void add_check_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_keys_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_sweep_command(CLI::App& app);

}  // namespace slurry
