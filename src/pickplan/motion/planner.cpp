#include "pickplan/motion/planner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "pickplan/collision/mbm.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/suggest.hpp"
#include "pickplan/motion/detail/ik_goals.hpp"
#include "pickplan/motion/detail/joint_space.hpp"
#include "pickplan/motion/detail/planners.hpp"
#include "pickplan/motion/constraint.hpp"
#include "pickplan/motion/grasp_rrt.hpp"
#include "pickplan/motion/simplify.hpp"

namespace pickplan::motion {

std::string_view to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved:
      return "solved";
    case PlanStatus::kTimeout:
      return "timeout";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
    case PlanStatus::kInvalidGoal:
      return "invalid_goal";
    case PlanStatus::kNoIk:
      return "no_ik";
    case PlanStatus::kInvalidRequest:
      return "invalid_request";
  }
  return "?";
}

namespace detail {

JointSpace::JointSpace(const robot::RobotModel& model, std::span<const int> active_joints)
    : dof(model.dof()) {
  if (active_joints.empty())
    for (int j = 0; j < dof; ++j) active.push_back(j);
  else
    active.assign(active_joints.begin(), active_joints.end());
  for (int qi : active) {
    const robot::Joint& J = model.joints[model.q_joints[qi]];
    const bool limited = J.has_position_limits && J.type != robot::JointType::kContinuous;
    lo.push_back(limited ? J.lower : -std::numbers::pi);
    hi.push_back(limited ? J.upper : std::numbers::pi);
    wraps.push_back(limited ? 0 : 1);
    any_wraps |= !limited;
  }
}

}  // namespace detail

namespace {

constexpr double kLimitTolerance = 1e-9;

std::string joint_name(const robot::RobotModel& m, int qi) {
  return m.joints[m.q_joints[qi]].name;
}

/// Empty when q is a finite configuration of the right size within the limits; else why not.
std::string configuration_problem(const robot::RobotModel& m, std::span<const double> q,
                                  std::string_view what) {
  std::ostringstream os;
  if (q.size() != static_cast<std::size_t>(m.dof())) {
    os << what << " has " << q.size() << " joint values, robot '" << m.name << "' has "
       << m.dof();
    return os.str();
  }
  for (int i = 0; i < m.dof(); ++i) {
    const robot::Joint& J = m.joints[m.q_joints[i]];
    if (!std::isfinite(q[i])) {
      os << what << ": joint " << J.name << " is NaN or infinite";
      return os.str();
    }
    if (J.has_position_limits && J.type != robot::JointType::kContinuous &&
        (q[i] < J.lower - kLimitTolerance || q[i] > J.upper + kLimitTolerance)) {
      os << what << ": joint " << J.name << " = " << q[i] << " is outside its limits [" << J.lower
         << ", " << J.upper << "]";
      return os.str();
    }
  }
  return {};
}

bool state_collides(const PlanningContext& ctx, std::span<const double> q) {
  if (!ctx.checker->in_collision(q)) return false;
  return ctx.exact ? ctx.exact->in_collision(q) : true;
}

/// " (what touches what)" when a checker can say, else "".
std::string collision_detail(const PlanningContext& ctx, std::span<const double> q) {
  std::string d = ctx.exact ? ctx.exact->describe_collision(q) : std::string();
  if (d.empty()) d = ctx.checker->describe_collision(q);
  return d.empty() ? d : " (" + d + ")";
}

bool pose_is_rigid(const robot::Pose& p) {
  if (!p.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = p.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}

/// Pose goals → joint goals for planners that take joint goals: IK of every pose (seeded at
/// the start), its collision-free solutions in `valid.goals`, each one's pose in `goal_map`.
/// Empty when that worked, else why not (and `st` says which status).
std::string solve_pose_goals(const PlanningContext& ctx, const MotionRequest& req,
                             const PlannerSettings& s, const Deadline& deadline,
                             MotionRequest& valid, std::vector<int>& goal_map, PlanStats& stats,
                             PlanStatus& st) {
  const Stopwatch watch;
  detail::IkGoals ik(*ctx.model, req);
  stats.analytic_ik = ik.analytic();
  const int dof = ctx.model->dof();
  std::vector<double> sols;
  const auto& poses = req.pose_goals.poses;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (deadline.expired()) {
      st = PlanStatus::kTimeout;
      stats.ik_s = watch.seconds();
      return "the budget ran out in the IK of the pose goals (" + std::to_string(i) + " of " +
             std::to_string(poses.size()) + " done)";
    }
    sols.clear();
    const int n = ik.solve(static_cast<int>(i), req.start, s.ik_solutions_per_pose,
                           std::min(0.01, deadline.remaining_s()), s.seed + i, sols);
    ++stats.ik_calls;
    stats.ik_solutions += static_cast<std::size_t>(n);
    for (int k = 0; k < n; ++k) {
      std::span<const double> q(sols.data() + static_cast<std::size_t>(k) * dof, dof);
      if (state_collides(ctx, q)) continue;
      valid.goals.emplace_back(q.begin(), q.end());
      goal_map.push_back(static_cast<int>(i));
      ++stats.ik_goals;
    }
  }
  stats.ik_s = watch.seconds();
  const std::string link = ctx.model->links[req.pose_goals.link].name;
  if (stats.ik_solutions == 0) {
    st = PlanStatus::kNoIk;
    return "no IK solution within the joint limits for " +
           (poses.size() == 1 ? std::string("the pose goal") : "any of the " + std::to_string(poses.size()) + " pose goals") +
           " of link " + link;
  }
  if (valid.goals.empty()) {
    st = PlanStatus::kInvalidGoal;
    return "every IK solution (" + std::to_string(stats.ik_solutions) + ") of the pose goals of link " +
           link + " is in collision";
  }
  return {};
}

std::string request_problem(const PlanningContext& ctx, const MotionRequest& req,
                            const PlannerSettings& s) {
  const robot::RobotModel& m = *ctx.model;
  if (!(s.budget_s > 0) || std::isnan(s.budget_s))
    return "budget must be > 0 s (got " + std::to_string(s.budget_s) + ")";
  if (!(s.resolution > 0) || !std::isfinite(s.resolution))
    return "resolution must be a positive number of radians";
  if (!(s.range >= 0) || !std::isfinite(s.range)) return "range must be >= 0 (0: default)";
  if (s.max_nodes < 2) return "max_nodes must be at least 2";
  if (s.lazy_states < 0) return "lazy_states must be >= 0 (0: no lazy edge checks)";
  std::vector<char> seen(m.dof(), 0);
  for (int qi : req.active_joints) {
    if (qi < 0 || qi >= m.dof())
      return "active joint index " + std::to_string(qi) + " is not a joint of robot '" + m.name +
             "' (0.." + std::to_string(m.dof() - 1) + ")";
    if (seen[qi]) return "joint " + joint_name(m, qi) + " is listed twice among the active joints";
    seen[qi] = 1;
  }
  const PoseGoals& pg = req.pose_goals;
  if (const GraspTarget* gt = req.grasp_target) {
    if (!req.goals.empty() || !pg.empty())
      return "the request has a grasp target and other goals; give one kind";
    if (!gt->object || !gt->hand) return "the grasp target needs an object and a hand";
    if (gt->tcp_link < 0 || gt->tcp_link >= static_cast<int>(m.links.size()))
      return "the grasp target's TCP link index " + std::to_string(gt->tcp_link) +
             " is not a link of robot '" + m.name + "'";
    if (!pose_is_rigid(gt->object_pose) || !pose_is_rigid(gt->tcp_offset))
      return "the grasp target's object pose or TCP offset is not a rigid transform";
    if (!(gt->cone_deg >= 0 && gt->cone_deg <= 90)) return "the grasp target's cone must lie in [0, 90] degrees";
    if (!(s.ik_goal_bias > 0 && s.ik_goal_bias <= 1)) return "ik_goal_bias must lie in (0, 1]";
  } else if (req.goals.empty() && pg.empty()) {
    return "the request has no goal";
  }
  if (!req.goals.empty() && !pg.empty())
    return "the request has both joint goals and pose goals; give one kind";
  if (!pg.empty()) {
    if (pg.link < 0 || pg.link >= static_cast<int>(m.links.size()))
      return "the pose goals' link index " + std::to_string(pg.link) + " is not a link of robot '" +
             m.name + "'";
    if (!pose_is_rigid(pg.tip_offset)) return "the pose goals' tip offset is not a rigid transform";
    for (std::size_t i = 0; i < pg.poses.size(); ++i)
      if (!pose_is_rigid(pg.poses[i]))
        return "pose goal " + std::to_string(i) + " is not a rigid transform (NaN, infinite, or a "
               "rotation that is not orthonormal)";
    if (!(s.ik_solutions_per_pose >= 1)) return "ik_solutions_per_pose must be >= 1";
    if (!(s.ik_goal_bias > 0 && s.ik_goal_bias <= 1)) return "ik_goal_bias must lie in (0, 1]";
  }
  if (auto p = configuration_problem(m, req.start, "start"); !p.empty()) return p;
  for (std::size_t g = 0; g < req.goals.size(); ++g) {
    if (req.goals[g].size() != req.start.size())
      return "goal " + std::to_string(g) + " has " + std::to_string(req.goals[g].size()) +
             " joint values, robot '" + m.name + "' has " + std::to_string(m.dof());
    if (!req.active_joints.empty())
      for (int i = 0; i < m.dof(); ++i)
        if (!seen[i] && std::abs(req.goals[g][i] - req.start[i]) > kLimitTolerance)
          return "goal " + std::to_string(g) + " moves joint " + joint_name(m, i) +
                 ", which is not among the active joints (the group)";
  }
  return {};
}

}  // namespace

MotionResult MotionPlanner::plan(const PlanningContext& ctx, const MotionRequest& req,
                                 const PlannerSettings& settings) {
  const Stopwatch watch;
  MotionResult r;
  r.seed = settings.seed;
  auto finish = [&](PlanStatus st, std::string msg) {
    r.status = st;
    r.message = std::move(msg);
    r.stats.total_s = watch.seconds();
    return r;
  };
  if (!ctx.model || !ctx.checker)
    return finish(PlanStatus::kInvalidRequest, "planning context without a robot or a checker");
  if (ctx.checker->dof() != ctx.model->dof() || (ctx.exact && ctx.exact->dof() != ctx.model->dof()))
    return finish(PlanStatus::kInvalidRequest, "checker and robot disagree on the joint count");
  if (auto p = request_problem(ctx, req, settings); !p.empty())
    return finish(PlanStatus::kInvalidRequest, p);
  std::optional<ConstrainedContext> constrained;
  PlanningContext used = ctx;
  if (const auto& pc = req.path_constraint) {
    const robot::RobotModel& m = *ctx.model;
    if (pc->link < 0 || pc->link >= static_cast<int>(m.links.size()))
      return finish(PlanStatus::kInvalidRequest, "the path constraint's link index " +
                                                     std::to_string(pc->link) + " is not a link of robot '" + m.name + "'");
    if (!pose_is_rigid(pc->target))
      return finish(PlanStatus::kInvalidRequest, "the path constraint's orientation is not a rotation");
    if (!pc->tolerance.allFinite() || pc->tolerance.minCoeff() < 0)
      return finish(PlanStatus::kInvalidRequest, "the path constraint's tolerances must be finite and >= 0");
    if (!ctx.constraint) {
      constrained.emplace(ctx, *pc, req.active_joints, settings.resolution);
      used = constrained->context();
    }
    if (auto v = used.constraint->violation(req.start); !v.empty())
      return finish(PlanStatus::kInvalidStart, "the start violates the orientation constraint of link " +
                                                   m.links[pc->link].name + " (" + v + ", margin included)");
    for (std::size_t g = 0; g < req.goals.size(); ++g)
      if (auto v = used.constraint->violation(req.goals[g]); !v.empty())
        return finish(PlanStatus::kInvalidGoal, "goal " + std::to_string(g) +
                                                    " violates the orientation constraint of link " +
                                                    m.links[pc->link].name + " (" + v + ", margin included)");
  }
  return plan_checked(used, req, settings, watch, r);
}

MotionResult MotionPlanner::plan_checked(const PlanningContext& ctx, const MotionRequest& req,
                                         const PlannerSettings& settings, const Stopwatch& watch,
                                         MotionResult& r) {
  auto finish = [&](PlanStatus st, std::string msg) {
    r.status = st;
    r.message = std::move(msg);
    r.stats.total_s = watch.seconds();
    return r;
  };
  if (plans_grasps() != (req.grasp_target != nullptr))
    return finish(PlanStatus::kInvalidRequest,
                  plans_grasps() ? "planner " + std::string(name()) +
                                       " needs a grasp target (an object and a hand), not goals"
                                 : "a grasp target needs the planner grasp-rrt");
  for (std::size_t g = 0; g < req.goals.size(); ++g)
    if (auto p = configuration_problem(*ctx.model, req.goals[g], "goal " + std::to_string(g));
        !p.empty())
      return finish(PlanStatus::kInvalidGoal, p);
  if (state_collides(ctx, req.start))
    return finish(PlanStatus::kInvalidStart,
                  "the start configuration is in collision" + collision_detail(ctx, req.start));
  MotionRequest valid;
  valid.start = req.start;
  valid.active_joints = req.active_joints;
  valid.path_constraint = req.path_constraint;
  // Joint goals: the free ones (goal_map: each one's index in the request). Pose goals: as they
  // are for a planner that samples them, else their free IK solutions as joint goals (goal_map:
  // each one's pose). A grasp target: as it is.
  std::vector<int> goal_map;
  const Deadline deadline(std::max(1e-9, settings.budget_s - watch.seconds()));
  if (req.grasp_target) {
    valid.grasp_target = req.grasp_target;
  } else if (!req.pose_goals.empty() && samples_pose_goals()) {
    valid.pose_goals = req.pose_goals;
  } else if (!req.pose_goals.empty()) {
    PlanStatus st = PlanStatus::kSolved;
    if (auto p = solve_pose_goals(ctx, req, settings, deadline, valid, goal_map, r.stats, st);
        !p.empty())
      return finish(st, p);
  } else {
    for (std::size_t g = 0; g < req.goals.size(); ++g)
      if (!state_collides(ctx, req.goals[g])) {
        valid.goals.push_back(req.goals[g]);
        goal_map.push_back(static_cast<int>(g));
      }
    if (valid.goals.empty())
      return finish(PlanStatus::kInvalidGoal,
                    req.goals.size() == 1 ? "the goal configuration is in collision" +
                                                collision_detail(ctx, req.goals[0])
                                          : "every goal configuration is in collision");
  }
  PlannerSettings s = settings;
  s.budget_s = std::max(1e-9, deadline.remaining_s());
  do_plan(ctx, valid, s, r);
  if (r.goal_index >= 0 && !goal_map.empty()) r.goal_index = goal_map[r.goal_index];
  r.seed = settings.seed;
  r.stats.total_s = watch.seconds();
  return r;
}

SimplifyResult MotionPlanner::simplify(const PlanningContext& ctx,
                                       std::span<const int> active_joints,
                                       const std::vector<std::vector<double>>& path,
                                       const SimplifySettings& settings) {
  return simplify_path(ctx, active_joints, path, settings);
}

std::unique_ptr<MotionPlanner> make_planner(std::string_view name) {
  if (name == "rrtc" || name == "rrt-connect") return detail::make_rrt_connect();
  if (name == "ikrrt" || name == "ik-rrt") return detail::make_ik_rrt();
  if (name == "grasp-rrt" || name == "grasprrt") return detail::make_grasp_rrt();
  if (name.starts_with("ompl:")) return detail::make_ompl_planner(name.substr(5));
  const std::vector<std::string> names = planner_names();
  throw InputError("unknown motion planner '" + std::string(name) + "'" +
                   did_you_mean(name, names) + "; valid: " + join_names(names));
}

std::vector<std::string> planner_names() {
  std::vector<std::string> v = {"rrtc", "ikrrt", "grasp-rrt"};
  for (const auto& n : detail::ompl_planner_names()) v.push_back("ompl:" + n);
  return v;
}

MotionRequest to_motion_request(const collision::MotionPlanRequest& req,
                                std::vector<int> active_joints) {
  MotionRequest mr;
  mr.start = req.start;
  if (!req.goal.empty()) mr.goals = {req.goal};
  if (!req.pose_goals.empty()) {
    mr.pose_goals.link = req.pose_link;
    mr.pose_goals.tip_offset = robot::Pose::Identity();
    mr.pose_goals.tip_offset.translation() = req.pose_offset;
    mr.pose_goals.poses = req.pose_goals;
  }
  mr.active_joints = std::move(active_joints);
  if (req.path_link >= 0)
    mr.path_constraint = OrientationConstraint{req.path_link, req.path_orientation, req.path_tolerance};
  return mr;
}

double path_length(const robot::RobotModel& model, const std::vector<std::vector<double>>& path,
                   std::span<const int> active_joints) {
  double len = 0;
  const int n = model.dof();
  for (std::size_t i = 1; i < path.size(); ++i) {
    double d = 0;
    if (active_joints.empty())
      for (int j = 0; j < n; ++j) d += (path[i][j] - path[i - 1][j]) * (path[i][j] - path[i - 1][j]);
    else
      for (int j : active_joints) d += (path[i][j] - path[i - 1][j]) * (path[i][j] - path[i - 1][j]);
    len += std::sqrt(d);
  }
  return len;
}

bool path_is_free(collision::CollisionChecker& checker,
                  const std::vector<std::vector<double>>& path, double resolution) {
  if (path.empty()) return false;
  if (path.size() == 1) return !checker.in_collision(path[0]);
  for (std::size_t i = 1; i < path.size(); ++i)
    if (checker.motion_in_collision(path[i - 1], path[i], resolution, nullptr,
                                    collision::CollisionChecker::StepNorm::kEuclidean))
      return false;
  return true;
}

}  // namespace pickplan::motion
