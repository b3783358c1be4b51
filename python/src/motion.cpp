// Motion planning from Python: `pickplan plan` for joint, pose and grasp-set goals and
// Grasp-RRT — plan, simplify and time-parameterize on the sphere checker with exact FCL
// re-checks near the start and goal.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <fstream>
#include <optional>

#include "bindings.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/motion/benchmark.hpp"
#include "pickplan/motion/constraint.hpp"
#include "pickplan/motion/grasp_rrt.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"
#include "pickplan/robot/trajectory.hpp"

namespace pickplan::python {
/// plan_motion's `path_constraints` as Python passes it; checked by path_constraint() with
/// messages naming the field (a caster only so that the signature and the stub say its type).
struct PathConstraintsArg {
  py::object value;
};
}  // namespace pickplan::python

namespace pybind11::detail {
template <>
struct type_caster<pickplan::python::PathConstraintsArg> {
  PYBIND11_TYPE_CASTER(pickplan::python::PathConstraintsArg,
                       const_name("Optional[List[Dict[str, Any]]]"));
  bool load(handle src, bool) {
    value.value = reinterpret_borrow<object>(src);
    return true;
  }
  static handle cast(const pickplan::python::PathConstraintsArg& a, return_value_policy, handle) {
    return a.value.inc_ref();
  }
};
}  // namespace pybind11::detail

namespace pickplan::python {
namespace {

py::array_t<double> path_array(const std::vector<std::vector<double>>& path, int dof) {
  py::array_t<double> a({static_cast<py::ssize_t>(path.size()), static_cast<py::ssize_t>(dof)});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < path.size(); ++i)
    for (int j = 0; j < dof; ++j) w(i, j) = path[i][j];
  return a;
}

/// The goals of plan_motion besides a joint goal: poses of a link, a grasp set on an object, or
/// (Grasp-RRT) the object alone.
struct GoalArgs {
  py::object pose_goals, grasps;
  std::string link;
  std::optional<Eigen::Matrix4d> tip_offset;
  std::optional<Hand> hand;
  std::optional<geometry::TriangleMesh> object;
  std::optional<Eigen::Matrix4d> object_pose;
  std::string palm_link, group;
  py::object path_constraints;  ///< see path_constraint (bindings.hpp)
  std::optional<std::string> request;  ///< a MotionPlanRequest YAML file
};

/// A list of 4 × 4 poses (`pose_goals`, a (k, 4, 4) array, or grasp dicts with their "pose").
std::vector<robot::Pose> pose_list(const py::object& items, const char* arg, bool dicts) {
  std::vector<robot::Pose> out;
  if (!py::isinstance<py::iterable>(items))
    throw py::type_error(std::string(arg) + ": expected a sequence of 4 x 4 poses");
  std::size_t i = 0;
  for (const auto& item : items) {
    const std::string where = std::string(arg) + "[" + std::to_string(i++) + "]";
    py::object m = py::reinterpret_borrow<py::object>(item);
    if (dicts && py::isinstance<py::dict>(item)) {
      if (!item.cast<py::dict>().contains("pose"))
        throw py::value_error(where + ": a grasp dict without 'pose' (plan_grasps or "
                              "GraspDatabase.grasps give them)");
      m = item.cast<py::dict>()["pose"];
    }
    Eigen::Matrix4d pose;
    try {
      pose = m.cast<Eigen::Matrix4d>();
    } catch (const py::cast_error&) {
      throw py::value_error(where + ": expected a 4 x 4 pose");
    }
    out.push_back(rigid_pose(pose, where.c_str()));
  }
  if (out.empty()) throw py::value_error(std::string(arg) + ": holds no pose");
  return out;
}

/// The robot link carrying the hand's palm frame (palm_link, else the hand's palm link name).
int palm_link(const robot::RobotModel& model, const hand::HandModel& h, const std::string& given) {
  const std::string palm = h.kinematics.links[h.palm_link].name;
  const int link = model.find_link(given.empty() ? palm : given);
  if (link >= 0) return link;
  if (given.empty())
    throw py::value_error("palm_link: the hand's palm link '" + palm + "' is not a link of robot '" +
                          model.name + "'; give the robot's link that carries the hand's palm "
                          "frame (e.g. panda_hand)");
  throw py::value_error("palm_link: '" + given + "' is not a link of robot '" + model.name + "'");
}

/// What plan_motion plans: the request, the scene (with the object as an obstacle) and the
/// Grasp-RRT target, from the arguments.
struct Query {
  motion::MotionRequest req;
  collision::Scene scene;
  std::optional<grasp::ObjectContext> object;
  motion::GraspTarget target;
  std::vector<std::string> hand_links;
  bool grasp_rrt = false, from_grasps = false;
  int goal_link = -1;

  Query(const Robot& rb, const py::handle& start, const py::handle& goal,
        const std::optional<std::string>& scene_path, const motion::MotionPlanner& planner,
        const GoalArgs& a) {
    const auto& model = rb.model();
    grasp_rrt = planner.plans_grasps();
    from_grasps = !a.grasps.is_none();
    const bool poses = !a.pose_goals.is_none();
    scene = scene_path ? collision::load_planning_scene(*scene_path) : collision::Scene{};
    if (a.request) {
      from_request(rb, *a.request, start, goal, poses, a);
    } else {
      from_arguments(rb, start, goal, poses, a);
    }
    if (from_grasps || grasp_rrt) add_object(model, a);
  }

  void from_arguments(const Robot& rb, const py::handle& start, const py::handle& goal, bool poses,
                      const GoalArgs& a) {
    const auto& model = rb.model();
    const int kinds = !goal.is_none() + poses + from_grasps + grasp_rrt;
    if (kinds != 1)
      throw py::value_error(std::string(kinds == 0 ? "no goal: " : "more than one goal: ") +
                            "give goal (joints), pose_goals (with link), grasps (with hand, "
                            "object, object_pose) or planner='grasp-rrt' (with hand, object, "
                            "object_pose), one of them");
    if (start.is_none())
      throw py::value_error("start: give the start configuration (dof values), or request");
    req.start = configuration(rb, start);
    req.active_joints = motion::group_active_joints(*rb.r, a.group);
    if (!goal.is_none()) req.goals = {configuration(rb, goal)};
    req.path_constraint = path_constraint(model, a.path_constraints);
    if (poses) {
      goal_link = model.find_link(a.link);
      if (goal_link < 0)
        throw py::value_error("link: '" + a.link + "' is not a link of robot '" + model.name +
                              "' (pose_goals are poses of this link)");
      req.pose_goals = {goal_link,
                        a.tip_offset ? rigid_pose(*a.tip_offset, "tip_offset") : robot::Pose::Identity(),
                        pose_list(a.pose_goals, "pose_goals", false)};
    }
  }

  /// `request`: a MotionPlanRequest YAML read as `pickplan plan --request` reads it (start,
  /// goals, group, path constraint); the arguments that would say the same again are refused.
  void from_request(const Robot& rb, const std::string& path, const py::handle& start,
                    const py::handle& goal, bool poses, const GoalArgs& a) {
    const auto drop = [](const std::string& arg, const char* field) {
      return py::value_error(arg + ": the request gives " + field + "; drop one");
    };
    if (!start.is_none()) throw drop("start", "the start (start_state)");
    if (!goal.is_none()) throw drop("goal", "the goals (goal_constraints)");
    if (poses) throw drop("pose_goals", "the goals (goal_constraints)");
    if (!a.group.empty()) throw drop("group", "the group (group_name)");
    const auto& robot = *rb.r;
    const bool goals_elsewhere = from_grasps || grasp_rrt;
    const auto mpr = collision::load_motion_plan_request(
        path, robot.model,
        goals_elsewhere ? collision::RequestGoal::kOptional : collision::RequestGoal::kRequired);
    if (goals_elsewhere && mpr.has_goal())
      throw InputError(path + ": has goal_constraints and " +
                       (grasp_rrt ? "planner='grasp-rrt'" : "grasps") + " gives goals too; drop one");
    req = motion::to_motion_request(
        mpr, motion::group_active_joints(robot, robot.srdf ? mpr.group_name : ""));
    if (req.path_constraint && !a.path_constraints.is_none())
      throw drop("path_constraints", "the path constraint (path_constraints)");
    if (!req.path_constraint) req.path_constraint = path_constraint(robot.model, a.path_constraints);
    if (!req.pose_goals.empty()) goal_link = req.pose_goals.link;
  }

  void add_object(const robot::RobotModel& model, const GoalArgs& a) {
    const char* needs = grasp_rrt ? "planner='grasp-rrt'" : "grasps";
    if (!a.hand || !a.object || !a.object_pose)
      throw py::value_error(std::string(needs) + " needs hand (the hand the robot carries), "
                            "object (its Mesh) and object_pose (4 x 4, in the robot's root frame)");
    const auto& h = *a.hand->h;
    for (const auto& l : h.kinematics.links) hand_links.push_back(l.name);
    goal_link = palm_link(model, h, a.palm_link);
    const robot::Pose object_pose = rigid_pose(*a.object_pose, "object_pose");
    scene.objects.push_back(
        {"object", {collision::Shape::triangle_mesh(
                       std::make_shared<const geometry::TriangleMesh>(*a.object), object_pose)}});
    if (from_grasps) {
      auto poses = pose_list(a.grasps, "grasps", true);
      for (auto& p : poses) p = object_pose * p;
      req.pose_goals = {goal_link, h.tcp, std::move(poses)};
      return;
    }
    object.emplace(*a.object);
    target.object = &*object;
    target.hand = &h;
    target.object_pose = object_pose;
    target.tcp_link = goal_link;
    target.tcp_offset = h.tcp;
    req.grasp_target = &target;
  }
};

/// The goal keys of `pickplan plan --json` for pose, grasp-set and Grasp-RRT goals.
void goal_keys(py::dict& d, const Query& q, const motion::MotionResult& r,
               const robot::RobotModel& model) {
  if (q.goal_link < 0) return;
  if (!q.grasp_rrt) d["pose_goals"] = q.req.pose_goals.poses.size();
  d["goal_link"] = model.links[q.goal_link].name;
  if (r.status == motion::PlanStatus::kSolved) {
    d["goal_index"] = r.goal_index;
    if (q.from_grasps) d["grasp_index"] = r.goal_index;
    if (r.grasp) d["grasp"] = grasp_dict(*r.grasp, q.hand_links);
  }
  if (q.grasp_rrt) {
    py::dict gs;
    gs["hypotheses"] = r.stats.grasp_hypotheses;
    gs["kept"] = r.stats.grasps_kept;
    gs["time_s"] = r.stats.grasp_s;
    d["grasp_search"] = gs;
  }
  py::dict ik;
  ik["analytic"] = r.stats.analytic_ik;
  ik["calls"] = r.stats.ik_calls;
  ik["solutions"] = r.stats.ik_solutions;
  ik["goals"] = r.stats.ik_goals;
  ik["time_s"] = r.stats.ik_s;
  d["ik"] = ik;
}

/// plan_motion's settings besides the goals: `pickplan plan`'s flags.
struct PlanArgs {
  std::string planner;
  double budget_s = 1;
  std::uint64_t seed = 0;
  double resolution = 1.0 / 32;
  bool certify = true, simplify = true, time_parameterize = true;
  std::string trajectory_out;
};

/// The CLI's "stats" key.
py::dict stats_dict(const motion::PlanStats& s) {
  py::dict d;
  d["nodes"] = s.nodes;
  d["iterations"] = s.iterations;
  d["edges_checked"] = s.edges_checked;
  d["states_checked"] = s.states_checked;
  d["exact_rechecks"] = s.exact_rechecks;
  d["edges_certified"] = s.edges_certified;
  d["certify_failures"] = s.certify_failures;
  d["certify_states"] = s.certify_states;
  return d;
}

/// Simplifies and time-parameterizes a solved path as `pickplan plan` does (the simplifier
/// gets what is left of the budget, at most 0.25 s), adding their keys to `d`.
void post_process(py::dict& d, motion::MotionPlanner& planner, const motion::PlanningContext& ctx,
                  const motion::MotionRequest& req, const motion::MotionResult& r,
                  const motion::PlannerSettings& ps, const PlanArgs& a) {
  const auto& model = *ctx.model;
  auto final_path = r.path;
  if (a.simplify) {
    motion::SimplifySettings ss;
    ss.seed = a.seed;
    ss.resolution = a.resolution;
    ss.certify_edges = ps.certify_edges;
    ss.budget_s = std::max(0.001, std::min(0.25, a.budget_s - r.stats.total_s));
    motion::SimplifyResult sr;
    {
      py::gil_scoped_release free;
      sr = planner.simplify(ctx, req.active_joints, r.path, ss);
    }
    final_path = sr.path;
    d["simplified_path"] = path_array(sr.path, model.dof());
    d["simplified_length"] = sr.length_after;
    d["simplify_s"] = sr.time_s;
  }
  if (!a.time_parameterize) return;
  motion::TimeParameterizeSettings ts;
  ts.resolution = a.resolution;
  motion::TimeParameterizeResult tr;
  {
    py::gil_scoped_release free;
    tr = motion::time_parameterize(ctx, req.active_joints, final_path, ts);
  }
  d["trajectory"] = py::module_::import("json").attr("loads")(robot::to_json(tr.trajectory));
  d["duration_s"] = tr.trajectory.duration();
  d["time_parameterize_s"] = tr.time_s;
  if (!a.trajectory_out.empty()) {
    std::ofstream f(a.trajectory_out);
    f << robot::to_json(tr.trajectory, 2) << "\n";
    if (!f) throw InputError(a.trajectory_out + ": cannot write the trajectory");
  }
}

py::dict plan_motion(const Robot& rb, const py::handle& start, const py::handle& goal,
                     const std::optional<std::string>& scene_path, const PlanArgs& a,
                     const GoalArgs& goals) {
  const auto& model = rb.model();
  auto planner = motion::make_planner(a.planner);
  if (!a.trajectory_out.empty() && !a.time_parameterize)
    throw py::value_error("trajectory_out: needs time_parameterize=True (the file holds the "
                          "time-parameterized trajectory)");
  Query q(rb, start, goal, scene_path, *planner, goals);
  collision::SphereChecker sphere(model, rb.r->spheres, q.scene, rb.r->acm);
  collision::FclChecker fcl(model, rb.r->links, q.scene);
  const bool ompl = a.planner.starts_with("ompl:");
  const motion::PlanningContext plain{
      &model, ompl ? static_cast<collision::CollisionChecker*>(&fcl) : &sphere,
      ompl ? nullptr : &fcl};
  // A path constraint: the planner, the simplifier and the time parameterization all check
  // it through the same constrained checkers (as `pickplan plan`).
  std::optional<motion::ConstrainedContext> constrained;
  if (q.req.path_constraint)
    constrained.emplace(plain, *q.req.path_constraint, q.req.active_joints, a.resolution);
  const motion::PlanningContext& ctx = constrained ? constrained->context() : plain;
  motion::PlannerSettings ps;
  ps.budget_s = a.budget_s;
  ps.seed = a.seed;
  ps.resolution = a.resolution;
  ps.certify_edges = a.certify && !ompl;  // OMPL's planners check at the resolution only
  py::dict d;
  d["planner"] = std::string(planner->name());
  d["spheres"] = rb.r->spheres.num_spheres();
  d["seed"] = a.seed;
  d["budget_s"] = a.budget_s;
  d["certified"] = ps.certify_edges;
  motion::MotionResult r;
  {
    py::gil_scoped_release free;
    r = planner->plan(ctx, q.req, ps);
  }
  d["status"] = std::string(motion::to_string(r.status));
  d["message"] = r.message;
  d["plan_s"] = r.stats.total_s;
  d["stats"] = stats_dict(r.stats);
  goal_keys(d, q, r, model);
  if (r.status != motion::PlanStatus::kSolved) return d;
  d["path"] = path_array(r.path, model.dof());
  d["path_length"] = motion::path_length(model, r.path, q.req.active_joints);
  post_process(d, *planner, ctx, q.req, r, ps, a);
  return d;
}

}  // namespace

void add_motion(py::module_& m) {
  m.def(
      "bench_motion",
      [](const Robot& robot, const std::string& problems, const std::string& planner,
         const std::string& baseline, double budget_s, std::uint64_t seed, std::size_t max_problems,
         double verify, double resolution, bool certify, bool exact_checker, bool per_problem) {
        if (!(budget_s > 0)) throw py::value_error("budget_s: must be > 0 s per problem");
        motion::make_planner(planner);
        const std::string base = baseline == "ompl" ? "ompl:RRTConnect" : baseline;
        if (!base.empty()) motion::make_planner(base);
        motion::BenchSettings s;
        s.planner = planner;
        s.baseline = base;
        s.plan.budget_s = budget_s;
        s.plan.seed = seed;
        s.plan.resolution = resolution;
        s.certify = certify;
        s.exact_checker = exact_checker;
        s.max_problems = max_problems;
        s.verify_resolution = verify;
        std::string text;
        {
          py::gil_scoped_release free;
          const auto list = motion::find_bench_problems(problems, robot.model().name);
          text = motion::to_json(motion::run_motion_benchmark(*robot.r, list, s), s, per_problem);
        }
        py::dict d = py::module_::import("json").attr("loads")(text);
        d["resolution"] = resolution;
        d["budget_s"] = budget_s;
        d["seed"] = seed;
        return d;
      },
      py::arg("robot"), py::arg("problems"), py::arg("planner") = "rrtc", py::arg("baseline") = "",
      py::arg("budget_s") = 10.0, py::arg("seed") = 0, py::arg("max_problems") = 0,
      py::arg("verify") = 0.0, py::arg("resolution") = 1.0 / 32, py::arg("certify") = false,
      py::arg("exact_checker") = false, py::arg("per_problem") = false,
      "`pickplan bench motion`: every problem of a MotionBenchMaker-style folder planned, "
      "simplified and time-parameterized; per-scene statistics (the CLI's JSON keys: planner, "
      "overall, scenes, problems with per_problem, baseline and speedup_median with a baseline "
      "such as 'ompl', certified with certify). GIL released.\n\n"
      ">>> r = pickplan.bench_motion(panda, 'problems/', baseline='ompl', max_problems=20)");
  m.def("motion_planner_names", &motion::planner_names,
        "Names of the motion planners (`pickplan plan --planner`), OMPL's with their prefix.");
  m.def(
      "plan_motion",
      [](const Robot& robot, const py::handle& start, const py::handle& goal,
         const std::optional<std::string>& scene, const std::string& planner, double budget_s,
         std::uint64_t seed, double resolution, bool certify, bool simplify,
         bool time_parameterize, const py::object& pose_goals, const std::string& link,
         const std::optional<Eigen::Matrix4d>& tip_offset, const py::object& grasps,
         const std::optional<Hand>& hand, const std::optional<geometry::TriangleMesh>& object,
         const std::optional<Eigen::Matrix4d>& object_pose, const std::string& palm_link,
         const std::string& group, const PathConstraintsArg& path_constraints,
         const std::string& trajectory_out, const std::optional<std::string>& request) {
        return plan_motion(robot, start, goal, scene,
                           {planner, budget_s, seed, resolution, certify, simplify,
                            time_parameterize, trajectory_out},
                           {pose_goals, grasps, link, tip_offset, hand, object, object_pose,
                            palm_link, group, path_constraints.value, request});
      },
      py::arg("robot"), py::arg("start") = py::none(), py::arg("goal") = py::none(),
      py::arg("scene") = py::none(), py::arg("planner") = "rrtc", py::arg("budget_s") = 1.0,
      py::arg("seed") = 0, py::arg("resolution") = 1.0 / 32, py::arg("certify") = true,
      py::arg("simplify") = true, py::arg("time_parameterize") = true, py::kw_only(),
      py::arg("pose_goals") = py::none(), py::arg("link") = "", py::arg("tip_offset") = py::none(),
      py::arg("grasps") = py::none(), py::arg("hand") = py::none(),
      py::arg("object") = py::none(), py::arg("object_pose") = py::none(),
      py::arg("palm_link") = "", py::arg("group") = "", py::arg("path_constraints") = py::none(),
      py::arg("trajectory_out") = "", py::arg("request") = py::none(),
      "`pickplan plan`: a collision-free path from `start` (dof values) to one goal, in `scene` "
      "(a MoveIt PlanningScene YAML; None: no obstacles), simplified and time-parameterized. "
      "The goal is one of: `goal` (dof values); `pose_goals` (4 x 4 poses of the robot's `link`, "
      "its frame `tip_offset` in it, in the root frame: the planner reaches any one); `grasps` "
      "(grasp dicts as plan_grasps or GraspDatabase.grasps give them, or 4 x 4 TCP poses, in "
      "the object frame) of `hand` on `object` (a Mesh, an obstacle) at `object_pose`, the "
      "hand's palm frame at the robot's `palm_link` (default: the hand's palm link name); or "
      "planner='grasp-rrt' with hand, object and object_pose (it finds the grasp). Pose and "
      "grasp goals: planner 'ikrrt' (IK-RRT) samples IK solutions while it plans, others plan "
      "to the IK solutions. `group`: the SRDF group whose joints move (default: all). "
      "`path_constraints`: MoveIt's path_constraints.orientation_constraints, a list of at most "
      "one dict {link (name), orientation (quaternion [x, y, z, w], 3 x 3 rotation or 4 x 4 "
      "pose; default identity), tolerance ([rx, ry, rz] rad about the target's axes, >= 0; "
      "default 3.5 each: free), frame (the robot's root link or empty)}: the rotation vector of "
      "target^-1 R(link) stays within +-tolerance at every checked state of the path, "
      "simplified path and trajectory. `trajectory_out`: also write the trajectory there as "
      "`pickplan plan --trajectory-out` does. `request`: a MoveIt MotionPlanRequest YAML as "
      "`pickplan plan --request` reads it, instead of start, goal, pose_goals, group and "
      "path_constraints (start_state, goal_constraints, group_name, path_constraints; its "
      "allowed_planning_time is not used: budget_s is); with grasps or planner='grasp-rrt' it "
      "gives the start only. With "
      "certify (the default, as `pickplan plan`) every edge of the path is proved free over its "
      "whole motion, not only at the resolution. A dict with the CLI's JSON keys: planner, "
      "spheres, seed, budget_s, certified, status "
      "(solved, timeout, no_ik, invalid_start, invalid_goal, ...), message, path ((k, dof) "
      "array), simplified_path, path_length, simplified_length, trajectory (JointTrajectory: "
      "joint_names, points[] with positions, velocities, accelerations, time_from_start), "
      "duration_s, stats, plan_s, simplify_s, time_parameterize_s; with pose or grasp goals also "
      "pose_goals, goal_link, goal_index, grasp_index, grasp (Grasp-RRT's, a grasp dict), "
      "grasp_search, ik. GIL released while planning.");
}

}  // namespace pickplan::python
