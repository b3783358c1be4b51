#pragma once
// Numerical inverse kinematics: damped least squares (Levenberg–Marquardt) with joint limits
// and seeded random restarts, returning several distinct solutions ranked by distance to
// the seed. Arms with fewer than 6 DoF get the least-squares pose, its residual and an honest
// "unreachable"; 7-DoF arms can fix a redundant joint and step it (PR2 free angle).
#include <array>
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
  /// Weights of the pose error components in the *target* frame: position x, y, z, then
  /// orientation x, y, z (the latter on top of orientation_weight). 0 drops a component, e.g.
  /// {1, 1, 1, 1, 1, 0} leaves the roll about the target's z free. The tolerances apply to
  /// the weighted errors; with unit weights (the default) these are the plain errors.
  std::array<double, 6> weights = {1, 1, 1, 1, 1, 1};
  /// q indices the solver may move (e.g. a group's joints); empty: all. The others keep
  /// their seed values.
  std::vector<int> joints;
  /// PR2-style free angle: the q index of a redundant joint to hold fixed (-1: none). Its
  /// value is stepped across its range by free_joint_step, starting at the seed's value and
  /// moving outward, alternating sides (the first side drawn from Rng(seed)); for each value
  /// the remaining joints are solved, from the seed and then free_joint_attempts - 1 random
  /// restarts. max_attempts does not apply in this mode.
  int free_joint = -1;
  double free_joint_step = 0.05;  ///< rad (m for a prismatic joint)
  int free_joint_attempts = 2;    ///< per free-joint value
};

struct IkSolution {
  std::vector<double> q;
  double position_error = 0;     ///< m
  double orientation_error = 0;  ///< rad
  double distance_to_seed = 0;   ///< rad (Euclidean in joint space)
  double residual = 0;           ///< norm of the weighted error vector the solver minimises
};

struct IkResult {
  /// kOk: at least one solution within tolerance; kTimeout: the budget ran out first;
  /// kNoResult: all attempts failed (unreachable, or reachable only approximately: `best`
  /// then holds the least-squares pose and its residual).
  Status status = Status::kNoResult;
  /// Every attempt ran to its end without reaching the tolerances (status kNoResult, not a
  /// timeout): the target is out of reach for this arm (e.g. an orientation a 5-DoF arm
  /// cannot take) as far as the search can tell; `best` holds how far off it is.
  bool unreachable = false;
  int free_values = 0;                ///< free-joint values tried (free-angle mode)
  std::vector<IkSolution> solutions;  ///< ranked by distance to the seed
  IkSolution best;                    ///< smallest weighted residual seen
  int attempts = 0;
  int iterations = 0;
  double time_s = 0;
  std::uint64_t seed = 0;
};

/// IK for the frame `tip_link` (with an optional fixed offset `tip_offset` in that link) to
/// reach `target` (base frame), starting from `q_seed` (size dof()). Throws InputError for a
/// bad link index, seed size, non-finite target, negative weight, joint index out of range or
/// a free joint that is not among the movable joints.
IkResult solve_ik(const RobotModel& model, RobotData& data, int tip_link, const Pose& target,
                  std::span<const double> q_seed, const IkSettings& settings = {},
                  const Pose& tip_offset = Pose::Identity());

}  // namespace pickplan::robot
