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
void add_hand_commands(CLI::App& app, Globals& g);
void add_grasp_commands(CLI::App& app, Globals& g);
/// The `grasps` group, created on first use (plan here; list/show/export in grasps_commands).
CLI::App& grasps_group(CLI::App& app);
/// `pickplan grasps plan` (grasps_plan_command.cpp).
void add_grasps_plan_command(CLI::App& grasps, Globals& g);

/// Runs `body`, mapping pickplan::InputError to exit code 2 with a one-line message
/// (and {"error": ...} on stdout when --json).
int guarded(const Globals& g, const std::function<int()>& body);

}  // namespace pickplan::cli
