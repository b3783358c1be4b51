#pragma once
// Numerical inverse kinematics: damped least squares (Levenberg–Marquardt) with joint limits
// and seeded random restarts, returning several distinct solutions ranked by distance to
// the seed. Arms with fewer than 6 DoF get the least-squares pose and an honest status.
#include <cstdint>
#include <span>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::robot {

struct IkSettings {
  double position_tolerance = 1e-4;     ///< m
  double orientation_tolerance = 1e-3;  ///< rad
  double orientation_weight = 0.2;      ///< metres per radian in the least-squares error
  int max_iterations = 60;              ///< per attempt
  int max_attempts = 50;                ///< the seed, then random restarts
  int max_solutions = 1;                ///< distinct solutions wanted (≥ 1)
  double distinct_distance = 1e-2;      ///< joint-space distance (rad) for "distinct"
  double timeout_s = 0.05;              ///< wall-clock budget for the whole query
  std::uint64_t seed = 0;               ///< restarts are drawn from Rng(seed)
};

struct IkSolution {
  std::vector<double> q;
  double position_error = 0;     ///< m
  double orientation_error = 0;  ///< rad
  double distance_to_seed = 0;   ///< rad (Euclidean in joint space)
};

struct IkResult {
  /// kOk: at least one solution within tolerance; kTimeout: the budget ran out first;
  /// kNoResult: all attempts failed (unreachable, or reachable only approximately: `best`
  /// then holds the least-squares pose and its residual).
  Status status = Status::kNoResult;
  std::vector<IkSolution> solutions;  ///< ranked by distance to the seed
  IkSolution best;                    ///< smallest weighted residual seen
  int attempts = 0;
  int iterations = 0;
  double time_s = 0;
  std::uint64_t seed = 0;
};

/// IK for the frame `tip_link` (with an optional fixed offset `tip_offset` in that link) to
/// reach `target` (base frame), starting from `q_seed` (size dof()). Throws InputError for a
/// bad link index, seed size or non-finite target.
IkResult solve_ik(const RobotModel& model, RobotData& data, int tip_link, const Pose& target,
                  std::span<const double> q_seed, const IkSettings& settings = {},
                  const Pose& tip_offset = Pose::Identity());

}  // namespace pickplan::robot
