#pragma once
// The CLI's subcommand groups. Each registers its subcommands and returns nothing; the
// chosen subcommand's callback stores its exit code in `exit_code`.
#include <CLI/CLI.hpp>

namespace pickplan::cli {

struct Globals {
  bool json = false;
  int verbosity = 0;
  int exit_code = 0;
};

void add_mesh_commands(CLI::App& app, Globals& g);
void add_robot_commands(CLI::App& app, Globals& g);
/// `robot acm` (collision module); call after add_robot_commands.
void add_robot_acm_command(CLI::App& app, Globals& g);
void add_hand_commands(CLI::App& app, Globals& g);
void add_grasp_commands(CLI::App& app, Globals& g);

/// Runs `body`, mapping pickplan::InputError to exit code 2 with a one-line message
/// (and {"error": ...} on stdout when --json).
int guarded(const Globals& g, const std::function<int()>& body);

}  // namespace pickplan::cli
