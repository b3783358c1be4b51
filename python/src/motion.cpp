// Motion planning from Python: `pickplan plan` for a joint goal — plan, simplify and
// time-parameterize on the sphere checker with exact FCL re-checks near the start and goal.
#include <pybind11/stl.h>

#include <optional>

#include "bindings.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/motion/benchmark.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"
#include "pickplan/robot/trajectory.hpp"

namespace pickplan::python {
namespace {

py::array_t<double> path_array(const std::vector<std::vector<double>>& path, int dof) {
  py::array_t<double> a({static_cast<py::ssize_t>(path.size()), static_cast<py::ssize_t>(dof)});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < path.size(); ++i)
    for (int j = 0; j < dof; ++j) w(i, j) = path[i][j];
  return a;
}

py::dict plan_motion(const Robot& rb, const py::handle& start, const py::handle& goal,
                     const std::optional<std::string>& scene_path, const std::string& planner_name,
                     double budget_s, std::uint64_t seed, double resolution, bool certify,
                     bool simplify, bool time_parameterize) {
  const auto& model = rb.model();
  const auto q0 = configuration(rb, start), q1 = configuration(rb, goal);
  auto planner = motion::make_planner(planner_name);
  const collision::Scene scene =
      scene_path ? collision::load_planning_scene(*scene_path) : collision::Scene{};
  collision::SphereChecker sphere(model, rb.r->spheres, scene, rb.r->acm);
  collision::FclChecker fcl(model, rb.r->links, scene);
  const bool ompl = planner_name.starts_with("ompl:");
  const motion::PlanningContext ctx{&model, ompl ? static_cast<collision::CollisionChecker*>(&fcl) : &sphere,
                                    ompl ? nullptr : &fcl};
  motion::MotionRequest req;
  req.start = q0;
  req.goals = {q1};
  motion::PlannerSettings ps;
  ps.budget_s = budget_s;
  ps.seed = seed;
  ps.resolution = resolution;
  ps.certify_edges = certify && !ompl;  // OMPL's planners check at the resolution only
  py::dict d;
  d["planner"] = std::string(planner->name());
  d["seed"] = seed;
  motion::MotionResult r;
  {
    py::gil_scoped_release free;
    r = planner->plan(ctx, req, ps);
  }
  d["status"] = std::string(motion::to_string(r.status));
  d["message"] = r.message;
  d["plan_s"] = r.stats.total_s;
  if (r.status != motion::PlanStatus::kSolved) return d;
  d["path"] = path_array(r.path, model.dof());
  auto final_path = r.path;
  if (simplify) {
    motion::SimplifySettings ss;
    ss.seed = seed;
    ss.resolution = resolution;
    ss.certify_edges = ps.certify_edges;
    motion::SimplifyResult sr;
    {
      py::gil_scoped_release free;
      sr = planner->simplify(ctx, {}, r.path, ss);
    }
    final_path = sr.path;
    d["simplified_path"] = path_array(sr.path, model.dof());
    d["path_length"] = sr.length_before;
    d["simplified_length"] = sr.length_after;
    d["simplify_s"] = sr.time_s;
  }
  if (time_parameterize) {
    motion::TimeParameterizeSettings ts;
    ts.resolution = resolution;
    motion::TimeParameterizeResult tr;
    {
      py::gil_scoped_release free;
      tr = motion::time_parameterize(ctx, {}, final_path, ts);
    }
    d["trajectory"] = py::module_::import("json").attr("loads")(robot::to_json(tr.trajectory));
    d["duration_s"] = tr.trajectory.duration();
    d["time_parameterize_s"] = tr.time_s;
  }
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
  m.def("plan_motion", &plan_motion, py::arg("robot"), py::arg("start"), py::arg("goal"),
        py::arg("scene") = py::none(), py::arg("planner") = "rrtc", py::arg("budget_s") = 1.0,
        py::arg("seed") = 0, py::arg("resolution") = 1.0 / 32, py::arg("certify") = true,
        py::arg("simplify") = true,
        py::arg("time_parameterize") = true,
        "`pickplan plan` with a joint goal: a collision-free path from `start` to `goal` "
        "(dof values each) in `scene` (a MoveIt PlanningScene YAML; None: no obstacles), "
        "simplified and time-parameterized; with certify (the default, as `pickplan plan`) every "
        "edge of the path is proved free over its whole motion, not only at the resolution. "
        "A dict with the CLI's JSON keys: status (solved, "
        "timeout, invalid_start, invalid_goal, ...), message, path ((k, dof) array), "
        "simplified_path, path_length, simplified_length, trajectory (JointTrajectory: "
        "joint_names, points[] with positions, velocities, accelerations, time_from_start), "
        "duration_s, plan_s, simplify_s, time_parameterize_s. GIL released while planning.");
}

}  // namespace pickplan::python
