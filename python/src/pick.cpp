// Picks from Python: `pickplan pick` — grasps, reachability, motion and the verifying
// simulation under one budget, on a scenario file.
#include <pybind11/stl.h>

#include <filesystem>
#include <optional>

#include "bindings.hpp"
#include "pickplan/pipeline/bench_pick.hpp"
#include "pickplan/pipeline/pick.hpp"
#include "pickplan/pipeline/scenario.hpp"
#include "pickplan/robot/trajectory.hpp"

namespace pickplan::python {
namespace {

py::dict pick(const std::string& scenario_path, const std::optional<std::string>& object,
              const std::optional<std::string>& position, const std::optional<std::string>& gripper,
              double budget_s, std::uint64_t seed, const std::string& grasp_planner, int grasps) {
  if (!(budget_s > 0)) throw py::value_error("budget_s: must be a positive number of seconds");
  if (grasps < 1) throw py::value_error("grasps: must be at least 1");
  auto scenario = pipeline::load_scenario(scenario_path);
  if (position) scenario = scenario.with_position(*position);
  if (gripper) scenario = scenario.with_hand(*gripper);
  pipeline::PickSettings s;
  s.budget_s = budget_s;
  s.seed = seed;
  s.grasp_planner = grasp_planner;
  s.grasps = grasps;
  const std::string part = object.value_or(scenario.parts.front().name);
  pipeline::PickResult r;
  {
    py::gil_scoped_release free;
    r = pipeline::plan_pick(scenario, part, s);
  }
  const auto json_loads = py::module_::import("json").attr("loads");
  py::dict d;
  d["scenario"] = scenario_path;
  d["part"] = r.part;
  d["position"] = scenario.position;
  d["gripper"] = std::filesystem::path(scenario.hand).stem().string();
  d["status"] = std::string(pipeline::to_string(r.status));
  d["message"] = r.message;
  d["seed"] = r.seed;
  d["part_turn_deg"] = r.part_turn_deg;
  const auto& C = r.counts;
  d["counts"] = py::dict(py::arg("grasps") = C.grasps, py::arg("tried") = C.tried,
                         py::arg("below_support") = C.below_support,
                         py::arg("turned_miss") = C.turned_miss, py::arg("no_ik") = C.no_ik,
                         py::arg("collides") = C.collides, py::arg("no_motion") = C.no_motion,
                         py::arg("sim_failed") = C.sim_failed);
  const auto& T = r.timings;
  d["timing"] = py::dict(py::arg("load_s") = T.load_s, py::arg("grasp_s") = T.grasp_s,
                         py::arg("ik_s") = T.ik_s, py::arg("motion_s") = T.motion_s,
                         py::arg("sim_s") = T.sim_s, py::arg("total_s") = T.total_s);
  if (r.grasp_rank > 0) {
    d["grasp"] = py::dict(py::arg("rank") = r.grasp_rank,
                          py::arg("pose") = Eigen::Matrix4d(r.grasp.pose.matrix()),
                          py::arg("epsilon") = r.grasp.quality.epsilon,
                          py::arg("force_closure") = r.grasp.quality.force_closure,
                          py::arg("turn_deg") = r.grasp_turn_deg,
                          py::arg("preshape") = r.grasp.preshape,
                          py::arg("planner") = r.grasp.planner);
    d["configurations"] = py::dict(py::arg("grasp") = r.grasp_q, py::arg("pregrasp") = r.pregrasp_q,
                                   py::arg("lift") = r.lift_q);
    d["approach"] = json_loads(robot::to_json(r.approach));
    d["lift"] = json_loads(robot::to_json(r.lift));
    d["simulation"] = py::dict(
        py::arg("success") = r.sim.success, py::arg("failed_phase") = r.sim.failed_phase,
        py::arg("reason") = r.sim.reason, py::arg("rise_m") = r.sim.rise,
        py::arg("disturbance_m") = r.sim.disturbance,
        py::arg("max_translation_m") = r.sim.max_translation,
        py::arg("sim_time_s") = r.sim.sim_time_s, py::arg("max_contacts") = r.sim.max_contacts,
        py::arg("max_constraints") = r.sim.max_constraints, py::arg("time_s") = r.sim.time_s);
  }
  return d;
}

py::dict bench_pick(const std::string& scenario_path, int runs, double budget_s, std::uint64_t seed,
                    const std::vector<std::string>& objects, const std::vector<std::string>& positions,
                    const std::vector<std::string>& grippers, bool check_infeasible,
                    int check_grasps, double check_budget_s) {
  if (check_grasps < 1) throw py::value_error("check_grasps: must be at least 1");
  if (!(check_budget_s > 0)) throw py::value_error("check_budget_s: must be a positive number of seconds");
  if (runs < 1) throw py::value_error("runs: must be at least 1");
  if (!(budget_s > 0)) throw py::value_error("budget_s: must be a positive number of seconds");
  const auto scenario = pipeline::load_scenario(scenario_path);
  pipeline::PickBenchSettings s;
  s.runs = runs;
  s.seed = seed;
  s.pick.budget_s = budget_s;
  s.parts = objects;
  s.positions = positions;
  s.grippers = grippers;
  s.check_infeasible = check_infeasible;
  s.feasibility.grasps_per_planner = check_grasps;
  s.feasibility.budget_s = check_budget_s;
  std::string text;
  {
    py::gil_scoped_release free;
    text = pipeline::to_json(pipeline::run_pick_benchmark(scenario, s));
  }
  py::dict d = py::module_::import("json").attr("loads")(text);
  d["runs"] = runs;
  d["budget_s"] = budget_s;
  d["seed"] = seed;
  return d;
}

/// A pick's simulated attempt run again (pipeline::replay_pick): `plan` is what pick() returns,
/// read as `pickplan sim grasp --plan` reads the CLI's plan file.
py::dict replay_pick(const py::dict& plan, double budget_s) {
  if (!(budget_s > 0)) throw py::value_error("budget_s: must be a positive number of seconds");
  // The keys the plan reader takes (the pose arrays of `grasp` are not JSON).
  py::dict keys;
  for (const char* k : {"scenario", "part", "position", "gripper", "part_turn_deg", "approach",
                        "lift", "simulation"}) {
    if (plan.contains(k)) keys[k] = plan[k];
  }
  if (plan.contains("grasp") && py::isinstance<py::dict>(plan["grasp"])) {
    const py::dict grasp = plan["grasp"].cast<py::dict>();
    keys["grasp"] = grasp.contains("preshape") ? py::dict(py::arg("preshape") = grasp["preshape"])
                                               : py::dict();
  }
  const std::string text = py::module_::import("json").attr("dumps")(keys).cast<std::string>();
  pipeline::PickPlan p = pipeline::parse_pick_plan(text, "plan");  // InputError: a ValueError
  const auto scenario =
      pipeline::load_scenario(p.scenario).with_position(p.position).with_hand(p.gripper);
  p.replay.budget_s = budget_s;
  sim::PickSimResult r;
  {
    py::gil_scoped_release free;
    r = pipeline::replay_pick(scenario, p.part, p.replay);
  }
  py::dict d;
  d["success"] = r.success;
  d["timed_out"] = r.timed_out;
  d["failed_phase"] = r.failed_phase;
  d["reason"] = r.reason;
  d["fingers_gripping"] = r.fingers_gripping;
  d["rise_m"] = r.rise;
  d["disturbance_m"] = r.disturbance;
  d["max_translation_m"] = r.max_translation;
  d["sim_time_s"] = r.sim_time_s;
  d["steps"] = r.steps;
  d["time_s"] = r.time_s;
  d["same_verdict"] = r.success == p.success && r.failed_phase == p.failed_phase;
  return d;
}

}  // namespace

void add_pick(py::module_& m) {
  m.def("replay_pick", &replay_pick, py::arg("plan"), py::arg("budget_s") = 60.0,
        "`pickplan sim grasp --plan`: run the simulated attempt of a pick (the dict pick() "
        "returns) again with the arm in its scenario; the verdict and measurements are the "
        "pipeline's (`same_verdict`). GIL released while simulating.\n\n"
        ">>> r = pickplan.replay_pick(pickplan.pick('data/scenarios/fdm_unloading.yaml'))");
  m.def("bench_pick", &bench_pick, py::arg("scenario"), py::arg("runs") = 30,
        py::arg("budget_s") = 20.0, py::arg("seed") = 0,
        py::arg("objects") = std::vector<std::string>{},
        py::arg("positions") = std::vector<std::string>{},
        py::arg("grippers") = std::vector<std::string>{}, py::arg("check_infeasible") = true,
        py::arg("check_grasps") = 1000, py::arg("check_budget_s") = 600.0,
        "`pickplan bench pick`: budgeted pick runs over every cell (part x arm position x "
        "gripper) of a scenario: ESP, ERT, per-component times and, for cells no run picked, "
        "the exhaustive reachability check. The CLI's JSON keys (scenario, prepared, cells, "
        "runs, budget_s, seed, time_s). GIL released.\n\n"
        ">>> r = pickplan.bench_pick('data/scenarios/fdm_unloading.yaml', runs=3)");
  m.def("pick", &pick, py::arg("scenario"), py::arg("object") = py::none(),
        py::arg("position") = py::none(), py::arg("gripper") = py::none(),
        py::arg("budget_s") = 20.0, py::arg("seed") = 0, py::arg("grasp_planner") = "auto",
        py::arg("grasps") = pipeline::PickSettings{}.grasps,
        "`pickplan pick`: plan a pick in a scenario (docs/pick.md) and verify it in physics. A "
        "dict with the CLI's JSON keys (status: success, ungraspable, unreachable, failed, "
        "timeout; message; counts; timing; and once a grasp was simulated grasp, "
        "configurations, simulation) plus the `approach` and `lift` JointTrajectories that "
        "`--out` writes. GIL released while planning.\\n\\n"
        ">>> r = pickplan.pick('data/scenarios/panda_table_pick.yaml', seed=2)");
}

}  // namespace pickplan::python
