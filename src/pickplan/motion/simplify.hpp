#pragma once
// Path post-processing that keeps a path collision-free: vertex reduction, random
// shortcuts, corner smoothing (every new edge checked at the resolution, with the same
// exact re-check near the ends as the planner).
#include <cstdint>
#include <span>
#include <vector>

#include "pickplan/motion/planner.hpp"

namespace pickplan::motion {

struct SimplifySettings {
  double budget_s = 0.05;        ///< wall-clock budget (s); the path so far is returned then
  std::uint64_t seed = 0;        ///< shortcut positions come from Rng(seed)
  double resolution = 1.0 / 32;  ///< Euclidean joint-space step between checked states
  int shortcut_failures = 5;     ///< stop shortcutting after this many misses in a row
  /// Corner-rounding passes (0: none; time parameterization rounds the corners anyway,
  /// with collision-checked blends).
  int smooth_rounds = 0;
  double exact_recheck_radius = 0.3;  ///< as PlannerSettings::exact_recheck_radius
  /// Every new edge is also certified free along its whole motion (as
  /// PlannerSettings::certify_edges); the input path's edges are taken as they are.
  bool certify_edges = false;
};

struct SimplifyResult {
  std::vector<std::vector<double>> path;
  double length_before = 0, length_after = 0;  ///< Euclidean, active joints
  double time_s = 0;
  std::size_t edges_checked = 0;
  std::size_t states_checked = 0;  ///< by the primary checker
  std::size_t exact_rechecks = 0;
  std::size_t edges_certified = 0;  ///< certify_edges: new edges proved free
  std::size_t certify_states = 0;   ///< configurations whose clearance certification computed
  bool timed_out = false;  ///< the budget ended it early (the path is still valid)
};

/// A shorter, smoother path with the same ends; every edge free at `resolution` for the
/// context's checker (re-checked exactly near the ends), and certified with certify_edges. Throws InputError for a path with
/// fewer than 2 states or states of the wrong size.
SimplifyResult simplify_path(const PlanningContext& ctx, std::span<const int> active_joints,
                             const std::vector<std::vector<double>>& path,
                             const SimplifySettings& settings = {});

}  // namespace pickplan::motion
