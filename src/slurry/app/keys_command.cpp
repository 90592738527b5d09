// `slurry keys`: every case-file key with its unit, default and allowed values (Markdown).
#include <iostream>

#include "slurry/app/commands.hpp"
#include "slurry/core/case.hpp"

namespace slurry {

void add_keys_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("keys", "list every case-file key (Markdown table)");
  cmd->callback([] { std::cout << key_reference_markdown(); });
}

}  // namespace slurry
