// `pickplan plan` (one motion query from MoveIt YAML) and `pickplan bench motion` (every
// problem of a MotionBenchMaker folder, optionally beside OMPL).
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "json_output.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "pickplan/motion/benchmark.hpp"
#include "pickplan/motion/constraint.hpp"
#include "pickplan/motion/grasp_rrt.hpp"
#include "pickplan/motion/ompl_log.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct PlanOptions {
  std::string urdf, srdf, scene, request, planner = "rrtc", trajectory_out;
  std::string grasps, hand, object, object_pose, unit = "auto", palm_link;
  double budget = 0;
  std::uint64_t seed = 0;
  double resolution = 1.0 / 32;
  bool no_simplify = false;
  bool no_certify = false;
};

json path_json(const std::vector<std::vector<double>>& path) {
  json j = json::array();
  for (const auto& q : path) j.push_back(q);
  return j;
}

int exit_code(motion::PlanStatus s, bool pose_goals) {
  switch (s) {
    case motion::PlanStatus::kSolved:
      return 0;
    case motion::PlanStatus::kTimeout:
    case motion::PlanStatus::kNoIk:
      return 1;
    case motion::PlanStatus::kInvalidGoal:
      return pose_goals ? 1 : 2;  // every IK solution collides: no path, not bad input
    default:
      return 2;
  }
}

/// The hand the robot carries and the object it is to grasp (--hand, --palm-link, --object,
/// --object-pose): the robot link at the hand's palm frame, the TCP in it, the object mesh
/// and pose; the object joins the scene as an obstacle.
struct HandAndObject {
  hand::HandModel hand;
  int palm = -1;
  robot::Pose object_pose = robot::Pose::Identity();
  geometry::TriangleMesh mesh;
};

HandAndObject hand_and_object(const Globals& g, const PlanOptions& o, const char* needed_by,
                              const robot::RobotModel& robot, collision::Scene& scene,
                              const Deadline& deadline) {
  if (o.hand.empty() || o.object.empty() || o.object_pose.empty())
    throw InputError(std::string(needed_by) +
                     " needs --hand (the hand the robot carries), --object (the object's "
                     "mesh) and --object-pose \"x y z qx qy qz qw\" (the object in the robot's "
                     "root frame)");
  HandAndObject out{hand::load_hand_by_name(o.hand), -1, parse_pose_flag(o.object_pose), {}};
  const std::string palm = out.hand.kinematics.links[out.hand.palm_link].name;
  out.palm = robot.find_link(o.palm_link.empty() ? palm : o.palm_link);
  if (out.palm < 0 && o.palm_link.empty())
    throw InputError("--hand " + o.hand + ": its palm link '" + palm + "' is not a link of robot '" +
                     robot.name + "'; give the robot's link that carries the hand's palm frame "
                     "with --palm-link (e.g. panda_hand)");
  if (out.palm < 0)
    throw InputError("--palm-link " + o.palm_link + ": not a link of robot '" + robot.name + "'");
  out.mesh = load_object_mesh(g, o.object, o.unit, deadline).mesh;
  scene.objects.push_back(
      {"object", {collision::Shape::triangle_mesh(
                     std::make_shared<const geometry::TriangleMesh>(out.mesh), out.object_pose)}});
  return out;
}

/// A grasp set as pose goals: the hand's TCP at the object pose ∘ each grasp pose.
struct GraspGoals {
  std::vector<robot::Pose> poses;
  std::vector<long> index;  ///< each pose's grasp in the file
};

GraspGoals grasp_goals(const PlanOptions& o, const HandAndObject& ho) {
  GraspGoals out;
  for (const auto& c : read_grasp_cases(o.grasps, std::nullopt, ho.hand)) {
    out.poses.push_back(ho.object_pose * c.pose);
    out.index.push_back(c.index);
  }
  if (out.poses.empty()) throw InputError("--grasps " + o.grasps + ": holds no grasp");
  return out;
}

json grasp_json(const grasp::Grasp& g, const hand::HandModel& hand) {
  return {{"pose", pose_json(g.pose)},
          {"force_closure", g.quality.force_closure},
          {"epsilon", g.quality.epsilon},
          {"preshape", g.preshape},
          {"preshape_q", g.preshape_q},
          {"final_q", g.final_q},
          {"contacts", contacts_json(g.contacts, link_names(hand))}};
}

int run_plan(const Globals& g, const PlanOptions& o) {
  // The budget covers the whole command from the process start: loading, setup, planning,
  // simplification and time parameterization.
  if (o.budget < 0) throw InputError("--budget " + std::to_string(o.budget) + ": give seconds > 0");
  auto planner = motion::make_planner(o.planner);  // unknown names fail before any loading
  motion::PlanningRobotSettings robot_settings;
  if (o.budget > 0) robot_settings.deadline = g.deadline(o.budget);  // else the request's
  std::optional<ProgressLine> line(std::in_place);
  if (line->enabled())
    robot_settings.progress = [&](const std::string& step) { line->show(step + " ..."); };
  const auto robot = motion::load_planning_robot(o.urdf, o.srdf, robot_settings);
  line.reset();
  const bool from_grasps = !o.grasps.empty();
  const bool grasp_rrt = planner->plans_grasps();
  if (grasp_rrt && from_grasps)
    throw InputError("--planner " + o.planner + " finds its own grasps: drop --grasps, or plan "
                     "into the grasp set with --planner ikrrt");
  const auto req = collision::load_motion_plan_request(
      o.request, robot.model,
      from_grasps || grasp_rrt ? collision::RequestGoal::kOptional
                               : collision::RequestGoal::kRequired);
  if ((from_grasps || grasp_rrt) && req.has_goal())
    throw InputError(o.request + ": has goal_constraints and " +
                     (grasp_rrt ? "--planner " + o.planner : std::string("--grasps")) +
                     " gives goals too; drop one");
  const double budget = o.budget > 0                       ? o.budget
                        : req.allowed_planning_time > 0 ? req.allowed_planning_time
                                                         : 5.0;
  const Deadline deadline = g.deadline(budget);
  collision::Scene scene = o.scene.empty() ? collision::Scene{}
                                           : collision::load_planning_scene(o.scene);
  std::optional<HandAndObject> ho;
  if (from_grasps || grasp_rrt)
    ho = hand_and_object(g, o, grasp_rrt ? "--planner grasp-rrt" : "--grasps", robot.model, scene,
                         deadline);
  GraspGoals grasps;
  if (from_grasps) grasps = grasp_goals(o, *ho);
  std::optional<grasp::ObjectContext> object;
  motion::GraspTarget target;
  if (grasp_rrt) {
    object.emplace(ho->mesh, deadline);
    target.object = &*object;
    target.hand = &ho->hand;
    target.object_pose = ho->object_pose;
    target.tcp_link = ho->palm;
    target.tcp_offset = ho->hand.tcp;
  }
  const double load_s = g.elapsed_s();
  const Stopwatch setup;
  collision::SphereChecker sphere(robot.model, robot.spheres, scene, robot.acm);
  collision::FclChecker fcl(robot.model, robot.links, scene);
  const bool ompl = o.planner.starts_with("ompl:");
  motion::PlanningContext plain{&robot.model, ompl ? static_cast<collision::CollisionChecker*>(&fcl)
                                                   : &sphere,
                                ompl ? nullptr : &fcl};
  const double setup_s = setup.seconds();
  motion::MotionRequest mr = motion::to_motion_request(
      req, motion::group_active_joints(robot, robot.srdf ? req.group_name : ""));
  if (from_grasps) mr.pose_goals = {ho->palm, ho->hand.tcp, grasps.poses};
  if (grasp_rrt) mr.grasp_target = &target;
  // A path constraint: the planner, the simplifier and the time parameterization all check
  // it through the same constrained checkers.
  std::optional<motion::ConstrainedContext> constrained;
  if (mr.path_constraint)
    constrained.emplace(plain, *mr.path_constraint, mr.active_joints, o.resolution);
  const motion::PlanningContext& ctx = constrained ? constrained->context() : plain;
  const bool pose_goals = !mr.pose_goals.empty() || grasp_rrt;
  motion::PlannerSettings ps;
  ps.seed = o.seed;
  ps.resolution = o.resolution;
  ps.budget_s = deadline.remaining_s();
  // Certified edges by default; OMPL's planners check at the resolution only.
  ps.certify_edges = !o.no_certify && !ompl;
  json out;
  out["planner"] = std::string(planner->name());
  out["spheres"] = robot.spheres.num_spheres();
  out["seed"] = o.seed;
  out["budget_s"] = budget;
  out["certified"] = ps.certify_edges;
  motion::MotionResult r;
  if (ps.budget_s <= 0) {
    r.status = motion::PlanStatus::kTimeout;
    r.message = "loading the robot and scene took " + std::to_string(load_s) + " s of the " +
                std::to_string(budget) + " s budget";
  } else {
    r = planner->plan(ctx, mr, ps);
  }
  out["status"] = std::string(motion::to_string(r.status));
  if (!r.message.empty()) out["message"] = r.message;
  if (pose_goals) {
    if (!grasp_rrt) out["pose_goals"] = mr.pose_goals.poses.size();
    out["goal_link"] = robot.model.links[grasp_rrt ? ho->palm : mr.pose_goals.link].name;
    if (r.status == motion::PlanStatus::kSolved) {
      out["goal_index"] = r.goal_index;
      if (from_grasps) out["grasp_index"] = grasps.index[r.goal_index];
      if (r.grasp) out["grasp"] = grasp_json(*r.grasp, ho->hand);
    }
    if (grasp_rrt)
      out["grasp_search"] = {{"hypotheses", r.stats.grasp_hypotheses},
                             {"kept", r.stats.grasps_kept},
                             {"time_s", r.stats.grasp_s}};
    out["ik"] = {{"analytic", r.stats.analytic_ik},
                 {"calls", r.stats.ik_calls},
                 {"solutions", r.stats.ik_solutions},
                 {"goals", r.stats.ik_goals},
                 {"time_s", r.stats.ik_s}};
  }
  json timing = {{"load_s", load_s},
                 {"sphere_model_s", robot.spheres_s},
                 {"sphere_model_from_cache", robot.spheres_from_cache},
                 {"setup_s", setup_s},
                 {"plan_s", r.stats.total_s}};
  if (r.status == motion::PlanStatus::kSolved) {
    out["path"] = path_json(r.path);
    out["path_length"] = motion::path_length(robot.model, r.path, mr.active_joints);
    std::vector<std::vector<double>> final_path = r.path;
    if (!o.no_simplify) {
      motion::SimplifySettings ss;
      ss.seed = o.seed;
      ss.resolution = o.resolution;
      ss.certify_edges = ps.certify_edges;
      ss.budget_s = std::max(0.001, std::min(0.25, deadline.remaining_s()));
      const auto sr = planner->simplify(ctx, mr.active_joints, r.path, ss);
      final_path = sr.path;
      out["simplified_path"] = path_json(sr.path);
      out["simplified_length"] = sr.length_after;
      timing["simplify_s"] = sr.time_s;
    }
    motion::TimeParameterizeSettings ts;
    ts.resolution = o.resolution;
    const auto tr = motion::time_parameterize(ctx, mr.active_joints, final_path, ts);
    timing["time_parameterize_s"] = tr.time_s;
    out["trajectory"] = json::parse(robot::to_json(tr.trajectory));
    out["duration_s"] = tr.trajectory.duration();
    if (!o.trajectory_out.empty()) {
      std::ofstream f(o.trajectory_out);
      f << robot::to_json(tr.trajectory, 2) << "\n";
      if (!f) throw InputError(o.trajectory_out + ": cannot write the trajectory");
    }
  }
  timing["total_s"] = g.elapsed_s();
  out["timing"] = timing;
  out["stats"] = {{"nodes", r.stats.nodes},
                  {"iterations", r.stats.iterations},
                  {"edges_checked", r.stats.edges_checked},
                  {"states_checked", r.stats.states_checked},
                  {"exact_rechecks", r.stats.exact_rechecks},
                  {"edges_certified", r.stats.edges_certified},
                  {"certify_failures", r.stats.certify_failures},
                  {"certify_states", r.stats.certify_states}};
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("status: %s%s%s\n", out["status"].get<std::string>().c_str(),
                r.message.empty() ? "" : " — ", r.message.c_str());
    if (r.status == motion::PlanStatus::kSolved)
      std::printf("path: %zu waypoints, length %.3f rad; trajectory %.3f s\n", r.path.size(),
                  out["path_length"].get<double>(), out["duration_s"].get<double>());
    if (grasp_rrt)
      std::printf("grasp search: %zu hypotheses, %zu force-closure grasps kept%s\n",
                  r.stats.grasp_hypotheses, r.stats.grasps_kept,
                  r.grasp ? (", reached one with ε " + std::to_string(r.grasp->quality.epsilon)).c_str()
                          : "");
    if (pose_goals && !grasp_rrt)
      std::printf("goals: %zu poses of %s%s; IK (%s) %zu calls, %zu solutions, %zu free\n",
                  mr.pose_goals.poses.size(), out["goal_link"].get<std::string>().c_str(),
                  r.status == motion::PlanStatus::kSolved
                      ? (", reached " + std::string(from_grasps ? "grasp " : "pose ") +
                         std::to_string(from_grasps ? grasps.index[r.goal_index] : r.goal_index))
                            .c_str()
                      : "",
                  r.stats.analytic_ik ? "closed form" : "numeric", r.stats.ik_calls,
                  r.stats.ik_solutions, r.stats.ik_goals);
    std::printf("time: load %.3f s, plan %.6f s, total %.3f s (planner %s, seed %llu)\n", load_s,
                r.stats.total_s, g.elapsed_s(), out["planner"].get<std::string>().c_str(),
                static_cast<unsigned long long>(o.seed));
  }
  if (r.status != motion::PlanStatus::kSolved) std::cerr << "plan: " << r.message << "\n";
  return exit_code(r.status, pose_goals);
}

struct BenchOptions {
  std::string urdf, srdf, problems, planner = "rrtc", baseline, log;
  double budget = 10;
  std::uint64_t seed = 0;
  std::size_t max_problems = 0;
  double verify = 0;
  double resolution = 1.0 / 32;
  double range = 0;
  int lazy_states = 8;
  bool per_problem = false;
  bool exact_checker = false;
  bool certify = false;
};

void print_run(const char* title, const motion::BenchRun& r) {
  std::printf("%s: %s\n", title, r.planner.c_str());
  std::printf("  %-18s %8s %8s %12s %12s %12s %10s %10s\n", "scene", "solved", "of", "median ms",
              "p95 ms", "simplify ms", "len before", "len after");
  auto row = [](const std::string& name, const motion::BenchSummary& s) {
    std::printf("  %-18s %8zu %8zu %12.4f %12.4f %12.4f %10.3f %10.3f\n", name.c_str(), s.solved,
                s.problems, 1e3 * s.median_planning_time_s, 1e3 * s.p95_planning_time_s,
                1e3 * s.median_simplify_time_s, s.median_path_length_before,
                s.median_path_length_after);
  };
  for (const auto& [name, s] : r.scenes) row(name, s);
  row("overall", r.overall);
}

int run_bench(const Globals& g, const BenchOptions& o) {
  if (!(o.budget > 0)) throw InputError("--budget must be > 0 s per problem");
  motion::make_planner(o.planner);
  std::string baseline = o.baseline;
  if (baseline == "ompl") baseline = "ompl:RRTConnect";
  if (!baseline.empty()) motion::make_planner(baseline);
  const auto robot = motion::load_planning_robot(o.urdf, o.srdf);
  const auto problems = motion::find_bench_problems(o.problems, robot.model.name);
  motion::BenchSettings s;
  s.planner = o.planner;
  s.baseline = baseline;
  s.plan.budget_s = o.budget;
  s.plan.seed = o.seed;
  s.plan.resolution = o.resolution;
  s.plan.range = o.range;
  s.plan.lazy_states = o.lazy_states;
  s.exact_checker = o.exact_checker;
  s.certify = o.certify;
  s.max_problems = o.max_problems;
  s.verify_resolution = o.verify;
  if (::isatty(STDERR_FILENO))
    s.progress = [](std::size_t done, std::size_t total) {
      std::fprintf(stderr, "\r\033[K%zu/%zu problems", done, total);
      if (done == total) std::fprintf(stderr, "\r\033[K");
    };
  const auto rep = motion::run_motion_benchmark(robot, problems, s);
  if (!o.log.empty()) motion::write_ompl_benchmark_log(o.log, rep, s);
  json out = json::parse(motion::to_json(rep, s, o.per_problem));
  out["sphere_model"] = {{"spheres", robot.spheres.num_spheres()},
                         {"from_cache", robot.spheres_from_cache},
                         {"seconds", robot.spheres_s}};
  out["model_setup_s"] = robot.load_s + robot.spheres_s;
  out["resolution"] = o.resolution;
  out["budget_s"] = o.budget;
  out["seed"] = o.seed;
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("robot %s: %zu spheres (model set up in %.2f s), resolution %.5f rad\n",
                rep.robot.c_str(), robot.spheres.num_spheres(), robot.load_s + robot.spheres_s,
                o.resolution);
    print_run("planner", rep.main);
    if (o.certify) print_run("planner, certified edges", rep.certified);
    if (!baseline.empty()) {
      print_run("baseline", rep.baseline);
      std::printf("speedup (median planning time): %.1fx\n", out["speedup_median"].get<double>());
    }
  }
  const bool all = rep.main.overall.solved == rep.main.overall.problems &&
                   (!o.certify || rep.certified.overall.solved == rep.certified.overall.problems);
  return all ? 0 : 1;
}

}  // namespace

void add_motion_commands(CLI::App& app, Globals& g) {
  auto po = std::make_shared<PlanOptions>();
  auto* plan = app.add_subcommand("plan", "plan a collision-free arm motion (MoveIt YAML in)");
  plan->add_option("--robot", po->urdf, "robot description (.urdf)")->required();
  plan->add_option("--srdf", po->srdf, "semantic description: groups, disabled collision pairs");
  plan->add_option("--scene", po->scene, "MoveIt PlanningScene YAML (obstacles)");
  plan->add_option("--request", po->request,
                   "MoveIt MotionPlanRequest YAML (start; goal: joint or pose constraints)")
      ->required();
  plan->add_option("--planner", po->planner,
                   "rrtc (default), ikrrt (IK-RRT, for pose and grasp goals), grasp-rrt "
                   "(Grasp-RRT: finds a grasp of --object with --hand and its motion) or "
                   "ompl:NAME (RRTConnect, RRTstar, BITstar, PRMstar, ...)");
  plan->add_option("--grasps", po->grasps,
                   "goals from a grasp set: the JSON of `pickplan grasps plan --json` (with "
                   "--hand, --object, --object-pose)");
  plan->add_option("--hand", po->hand, "the hand the grasps are for (mounted on the robot)");
  plan->add_option("--object", po->object, "the object mesh the grasps were planned on");
  plan->add_option("--object-pose", po->object_pose,
                   "\"x y z qx qy qz qw\": the object in the robot's root frame");
  plan->add_option("--palm-link", po->palm_link,
                   "the robot's link at the hand's palm frame (default: the hand's palm link name)");
  plan->add_option("--unit", po->unit, "the object mesh's unit (default: from the file)");
  plan->add_option("--budget", po->budget,
                   "wall-clock budget of the whole command, s (default: the request's "
                   "allowed_planning_time, else 5)");
  plan->add_option("--seed", po->seed, "random seed (default 0); same seed, same path")
      ->check(kUnsignedInteger);
  plan->add_option("--resolution", po->resolution, "edge check step, rad (default 1/32)");
  plan->add_option("--trajectory-out", po->trajectory_out,
                   "write the time-parameterized trajectory (JointTrajectory JSON) here");
  plan->add_flag("--no-simplify", po->no_simplify, "keep the planner's raw path");
  plan->add_flag("--no-certify", po->no_certify,
                 "check edges at --resolution only (default: also certify every path edge "
                 "free along its whole motion; OMPL planners: never)");
  plan->add_flag("--json", g.json, "machine-readable output");
  plan->footer(
      "Example:\n  pickplan plan --robot panda.urdf --srdf panda.srdf --scene scene0001.yaml "
      "--request request0001.yaml --json\n"
      "  pickplan plan --robot panda.urdf --srdf panda.srdf --request start.yaml --planner "
      "ikrrt --grasps grasps.json --hand franka_hand --palm-link panda_hand --object part.stl --object-pose \"0.5 0 "
      "0.4 0 0 0 1\"\n"
      "  pickplan plan --robot panda.urdf --srdf panda.srdf --request start.yaml --planner "
      "grasp-rrt --hand franka_hand --palm-link panda_hand --object part.stl --object-pose "
      "\"0.5 0 0.4 0 0 0 1\"\n"
      "Exit codes: 0 solved, 1 no path within the budget, no IK solution, or every IK solution "
      "of the pose goals in collision, 2 bad input (unreadable files, start or joint goal in "
      "collision or outside the limits, unknown joints or planner).");
  plan->callback([&g, po] { g.exit_code = guarded(g, [&] { return run_plan(g, *po); }); });

  auto* bench = app.add_subcommand("bench", "benchmarks");
  bench->require_subcommand(1);
  auto bo = std::make_shared<BenchOptions>();
  auto* motion = bench->add_subcommand("motion", "plan every problem of a MotionBenchMaker folder");
  motion->add_option("--robot", bo->urdf, "robot description (.urdf)")->required();
  motion->add_option("--srdf", bo->srdf, "semantic description (disabled collision pairs)");
  motion->add_option("--problems", bo->problems,
                     "folder with sceneNNNN.yaml + requestNNNN.yaml (an extracted MBM tarball)")
      ->required();
  motion->add_option("--planner", bo->planner, "planner to measure (default rrtc)");
  motion->add_option("--baseline", bo->baseline,
                     "also run this planner on the exact FCL checker: ompl (= ompl:RRTConnect) "
                     "or ompl:NAME");
  motion->add_option("--budget", bo->budget, "per-problem planning budget, s (default 10)");
  motion->add_option("--seed", bo->seed, "random seed (default 0)")->check(kUnsignedInteger);
  motion->add_option("--resolution", bo->resolution, "edge check step, rad (default 1/32)");
  motion->add_option("--range", bo->range,
                     "longest tree extension, rad (default 0: 0.2 x the joint box diagonal)");
  motion->add_option("--lazy-states", bo->lazy_states,
                     "states an edge is checked at while the trees grow (default 8; 0: all)");
  motion->add_option("--max-problems", bo->max_problems,
                     "an even sample of this many problems (default: all)");
  motion->add_option("--verify", bo->verify,
                     "re-check every path with the exact checker at this step, rad (0: off)");
  motion->add_option("--log", bo->log, "write OMPL's benchmark log format here (Planner Arena)");
  motion->add_flag("--json", g.json, "machine-readable output");
  motion->add_flag("--per-problem", bo->per_problem, "JSON: also every problem's record");
  motion->add_flag("--certify", bo->certify,
                   "also run the planner with certified edges on the same problems (JSON: "
                   "certified)");
  motion->add_flag("--exact-checker", bo->exact_checker,
                   "plan on the exact FCL checker instead of the sphere checker");
  motion->footer(
      "Example:\n  tar -xjf panda_problems.tar.bz2 && pickplan bench motion --robot panda.urdf "
      "--srdf panda.srdf --problems problems --baseline ompl --json\n"
      "Planning time: the checkers' scene setup plus the planner call, per problem.\n"
      "Exit codes: 0 every problem solved, 1 some not, 2 bad input.");
  motion->callback([&g, bo] { g.exit_code = guarded(g, [&] { return run_bench(g, *bo); }); });
}

}  // namespace pickplan::cli
