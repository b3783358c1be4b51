#pragma once
// Budgeted-run statistics of picks, as CAROL defines them, over the cells of a scenario
// (part × arm position × gripper): ESP = successful runs / runs; ERT = mean wall time of the
// successful runs, each run timed from reading the scenario to the verified plan.
#include <cstdint>
#include <string>
#include <vector>

#include "pickplan/pipeline/pick.hpp"

namespace pickplan::pipeline {

struct PickBenchSettings {
  int runs = 30;                 ///< per cell, seeds seed, seed + 1, ...
  std::uint64_t seed = 0;
  PickSettings pick;             ///< budget per run and the rest (its seed is replaced)
  std::vector<std::string> parts, positions, grippers;  ///< empty: all of the scenario's
  /// Run the exhaustive check (check_feasibility) on every cell where no run succeeded.
  bool check_infeasible = true;
  FeasibilitySettings feasibility;
};

struct PickCell {
  std::string part, position, gripper;
  int runs = 0, successes = 0;
  double esp = 0;                ///< successes / runs
  double ert_s = -1;             ///< mean wall time of the successful runs; < 0: none succeeded
  int turned_successes = 0;      ///< successful runs that needed the part turned on the bed
  /// 1: feasible (a run succeeded, or the exhaustive check found a reachable grasp); 0:
  /// infeasible by the exhaustive check; -1: unknown (no success and no completed check).
  int feasible = -1;
  bool checked = false;          ///< the exhaustive check ran (feasibility holds its report)
  FeasibilityReport feasibility;
  std::string reason;            ///< the last failed run's status and message
  PickTimings mean;              ///< mean per-component time over all runs
};

struct PartPreparation {
  std::string part;
  double time_s = 0;  ///< prepare_part_cache: computed, or read back from the disk cache
};

struct PickBenchResult {
  std::string scenario;
  /// Per-part preparation before the timed runs (pick.hpp: prepare_part_cache).
  std::vector<PartPreparation> prepared;
  std::vector<PickCell> cells;
  double time_s = 0;
};

/// Throws InputError for names the scenario lacks.
PickBenchResult run_pick_benchmark(const Scenario& scenario, const PickBenchSettings& settings);

/// The result as `pickplan bench pick --json` prints it (docs/pick.md): scenario, prepared,
/// cells, time_s (JSON text; the CLI adds runs, budget_s and seed).
std::string to_json(const PickBenchResult& result);

}  // namespace pickplan::pipeline
