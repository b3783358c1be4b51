#pragma once
// Motion planning: one planner interface (a problem and settings in, a result out) with
// RRT-Connect as the default implementation. Paths are joint-space polylines whose every
// edge has been collision-checked at the stated resolution; continuous joints are unwrapped
// along a path (consecutive values differ by at most π), so the straight line between two
// consecutive states is the motion that was checked.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/collision/checker.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::collision {
struct MotionPlanRequest;
}
namespace pickplan::grasp {
struct Grasp;
}

namespace pickplan::motion {

enum class PlanStatus {
  kSolved,          ///< a path from the start to a goal
  kTimeout,         ///< the budget ran out before a path was found
  kInvalidStart,    ///< the start collides or lies outside the joint limits
  kInvalidGoal,     ///< every goal collides or lies outside the joint limits
  kNoIk,            ///< a pose or grasp goal without an inverse-kinematics solution
  kInvalidRequest,  ///< sizes, joint names, budget or settings that make no request
};
std::string_view to_string(PlanStatus s);

/// Goals given as poses of a robot frame, e.g. a grasp set (one pose per grasp): the planner
/// reaches any one of them. Configurations come from inverse kinematics: closed form where
/// the chain allows it (robot::AnalyticIk, UR-family arms), numeric otherwise, moving only
/// the active joints.
struct PoseGoals {
  int link = -1;                                     ///< the link whose frame reaches a pose
  robot::Pose tip_offset = robot::Pose::Identity();  ///< the frame in that link
  std::vector<robot::Pose> poses;                    ///< in the robot's root frame
  bool empty() const { return poses.empty(); }
};

struct GraspTarget;
class ConstrainedContext;

/// A path constraint (MoveIt path_constraints.orientation_constraints): the link's orientation
/// along the whole motion. The rotation vector of target⁻¹ · R(link), in the target frame,
/// must lie within ±tolerance per axis (rad; ≥ π leaves an axis free). motion/constraint.hpp.
struct OrientationConstraint {
  int link = -1;
  robot::Pose target = robot::Pose::Identity();  ///< the wanted orientation (rotation used)
  robot::Vec3 tolerance = robot::Vec3::Constant(3.5);
};

/// One planning query. Configurations are full robot configurations (size model.dof(), the
/// model's q order); only `active_joints` move, the others stay at their start values.
/// Goals are joint-space (`goals`) or poses (`pose_goals`), not both.
struct MotionRequest {
  std::vector<double> start;
  /// Joint-space goals: the planner reaches any one of them.
  std::vector<std::vector<double>> goals;
  /// q indices that may move (a MoveIt group's joints); empty: every joint.
  std::vector<int> active_joints;
  PoseGoals pose_goals;
  /// Grasp-RRT ("grasp-rrt"): the object to grasp (motion/grasp_rrt.hpp), instead of goals.
  /// Not owned.
  const GraspTarget* grasp_target = nullptr;
  /// Kept at every checked state of the path (start and goals included).
  std::optional<OrientationConstraint> path_constraint{};
};

struct PlannerSettings {
  double budget_s = 1.0;         ///< wall-clock budget of the whole call (s), > 0
  std::uint64_t seed = 0;        ///< the planner's random numbers come from Rng(seed)
  double resolution = 1.0 / 32;  ///< largest Euclidean joint-space step between checked states
  /// Largest joint-space length (Euclidean) of one tree extension; 0: 1 rad, or 0.2 × the
  /// diagonal of the active joints' box when that is shorter (OMPL's default). On the MBM
  /// Panda problems 1 rad halves the median and cuts the 95th percentile 6× against
  /// OMPL's 2.6 rad (docs/BENCHMARKS.md).
  double range = 0;
  /// States the (conservative) primary checker calls colliding within this Euclidean joint
  /// distance of the start or a goal are checked again by the exact checker, when there is
  /// one: a start or goal close to an obstacle stays reachable.
  double exact_recheck_radius = 0.3;
  std::size_t max_nodes = 200000;  ///< both trees together; reaching it ends the search
  /// Lazy edge checks while the trees grow: an edge is checked at its first lazy_states
  /// coarse-to-fine states, and in full only once it lies on a path between the trees
  /// (0: every edge in full at once). Returned paths are always checked in full.
  int lazy_states = 8;
  /// Pose goals, planners that take joint goals: IK solutions asked per pose before planning
  /// (numeric IK; closed-form IK gives all of its branches).
  int ik_solutions_per_pose = 4;
  /// IK-RRT: the probability per iteration of drawing a pose goal and adding its collision-
  /// free IK solutions as roots of the goal tree.
  double ik_goal_bias = 0.1;
  /// Every edge of the returned path is also certified free along its whole motion
  /// (CollisionChecker::certify_motion: clearances of the primary checker's model against a
  /// bound on how far the robot moves, the exact checker's near the start and goals); an edge
  /// that fails is removed with its subtree, as a lazy edge that collides, and the search goes
  /// on. Needs a primary checker that certifies (the sphere checker): else invalid_request.
  /// RRT-Connect, IK-RRT and Grasp-RRT; OMPL's planners refuse it.
  bool certify_edges = false;
};

/// Where a call's time went and how much work it did.
struct PlanStats {
  double total_s = 0;  ///< whole call, validation included
  std::size_t nodes = 0;
  std::size_t iterations = 0;
  std::size_t edges_checked = 0;
  std::size_t states_checked = 0;  ///< primary-checker states, endpoints' checks included
  std::size_t exact_rechecks = 0;  ///< states the exact checker decided
  std::size_t lazy_removed = 0;    ///< tree nodes removed when their lazy edge failed in full
  std::size_t edges_certified = 0;   ///< certify_edges: path edges proved free
  std::size_t certify_failures = 0;  ///< certify_edges: path edges that could not be proved
  std::size_t certify_states = 0;    ///< configurations whose clearance certification computed
  std::size_t ik_calls = 0;        ///< pose goals: IK queries
  std::size_t ik_solutions = 0;    ///< their solutions within the joint limits
  std::size_t ik_goals = 0;        ///< of those, collision-free: the goal configurations
  double ik_s = 0;                 ///< time in IK and in checking its solutions
  bool analytic_ik = false;        ///< IK was closed-form
  std::size_t grasp_hypotheses = 0;  ///< Grasp-RRT: candidates evaluated
  std::size_t grasps_kept = 0;       ///< of those, distinct force-closure grasps (ε ≥ min)
  double grasp_s = 0;                ///< time in proposing and evaluating them
};

struct MotionResult {
  PlanStatus status = PlanStatus::kInvalidRequest;
  std::string message;  ///< why, for every status but kSolved
  std::vector<std::vector<double>> path;  ///< start ... goal, each full size dof()
  /// Which request goal the path reaches: an index into `goals`, or into `pose_goals.poses`
  /// for a pose-goal request, or into the grasps Grasp-RRT kept.
  int goal_index = -1;
  /// Grasp-RRT: the grasp the path reaches (object frame), null otherwise.
  std::shared_ptr<const grasp::Grasp> grasp;
  std::uint64_t seed = 0;
  PlanStats stats;
};

/// What a planner plans against: the robot, the primary (fast, conservative) checker and an
/// optional exact checker for states near the start and goals. Both checkers must be set up
/// for the same scene. Not owned.
struct PlanningContext {
  const robot::RobotModel* model = nullptr;
  collision::CollisionChecker* checker = nullptr;
  collision::CollisionChecker* exact = nullptr;  ///< may be null
  /// Set when the checkers above enforce a path constraint (ConstrainedContext::context()):
  /// planners project their samples onto it.
  ConstrainedContext* constraint = nullptr;
};

struct SimplifySettings;
struct SimplifyResult;

class MotionPlanner {
 public:
  virtual ~MotionPlanner() = default;
  /// Checks the request (sizes, finite values, limits, active joints, budget), the start and
  /// goal states, then plans. Never throws for a bad request: the status says why.
  MotionResult plan(const PlanningContext& ctx, const MotionRequest& req,
                    const PlannerSettings& settings);
  virtual std::string_view name() const = 0;
  /// Whether the planner draws IK solutions of pose goals itself while it plans (IK-RRT);
  /// otherwise plan() turns pose goals into joint goals first.
  virtual bool samples_pose_goals() const { return false; }
  /// Whether the planner takes a GraspTarget (Grasp-RRT).
  virtual bool plans_grasps() const { return false; }
  /// Post-processes a path of this planner: pickplan's simplify_path by default; the OMPL
  /// adapter uses OMPL's PathSimplifier (for a like-for-like baseline).
  virtual SimplifyResult simplify(const PlanningContext& ctx, std::span<const int> active_joints,
                                  const std::vector<std::vector<double>>& path,
                                  const SimplifySettings& settings);

 protected:
  /// plan() after the request checks, with the path constraint (if any) in ctx's checkers.
  MotionResult plan_checked(const PlanningContext& ctx, const MotionRequest& req,
                            const PlannerSettings& settings, const Stopwatch& watch,
                            MotionResult& r);
  /// Plans between a valid start and valid goals (`req.goals` holds only those; plan() maps
  /// goal_index back to the caller's request); for a planner that samples pose goals,
  /// `req.goals` is empty and `req.pose_goals` holds the validated poses. Fills path, status,
  /// message, stats.
  virtual void do_plan(const PlanningContext& ctx, const MotionRequest& req,
                       const PlannerSettings& settings, MotionResult& result) = 0;
};

/// "rrtc" (RRT-Connect); "ikrrt" (IK-RRT: RRT-Connect whose goal tree is rooted at IK
/// solutions of the pose goals drawn while it grows); "grasp-rrt" (Grasp-RRT: grasp
/// hypotheses proposed while planning, motion/grasp_rrt.hpp); "ompl:NAME" for OMPL's planners (RRTConnect, RRTstar, BITstar,
/// PRMstar, ...). Throws InputError naming the valid names for anything else.
std::unique_ptr<MotionPlanner> make_planner(std::string_view name);
/// Names make_planner accepts (OMPL ones with their prefix).
std::vector<std::string> planner_names();

/// The planner's request for a MoveIt MotionPlanRequest: its start, and its joint goal or its
/// pose goals; `active_joints` as MotionRequest's.
MotionRequest to_motion_request(const collision::MotionPlanRequest& req,
                                std::vector<int> active_joints = {});

/// Euclidean joint-space length of a path over the active joints (every joint when empty).
double path_length(const robot::RobotModel& model, const std::vector<std::vector<double>>& path,
                   std::span<const int> active_joints = {});

/// Whether every edge of `path` is free at `resolution` (Euclidean step) for `checker`.
bool path_is_free(collision::CollisionChecker& checker, const std::vector<std::vector<double>>& path,
                  double resolution);

}  // namespace pickplan::motion
