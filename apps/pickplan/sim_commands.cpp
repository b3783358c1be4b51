// `pickplan sim grasp`: judge grasps in physics (MuJoCo) with a free-floating hand, or a pick
// plan's grasp (`--plan`, from `pickplan pick --out`) with the arm in its scenario.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/pipeline/pick.hpp"
#include "pickplan/pipeline/scenario.hpp"
#include "pickplan/robot/trajectory.hpp"
#include "pickplan/sim/grasp_sim.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct SimGraspOptions {
  std::string object, unit = "auto", hand, pose, preshape, grasps, mjcf_out, plan;
  std::optional<long> index;
  double mass = 0, density = 1000, budget = 60;
  sim::SimSettings sim;
};

json result_json(const GraspCase& c, const sim::GraspSimResult& r) {
  json j = {{"holds", r.holds},
            {"failed_phase", r.failed_phase},
            {"reason", r.reason},
            {"timed_out", r.timed_out},
            {"fingers_gripping", r.fingers_gripping},
            {"fingers_at_end", r.fingers_at_end},
            {"max_translation_m", r.max_translation},
            {"max_rotation_rad", r.max_rotation},
            {"closed_q", r.closed_q},
            {"sim_time_s", r.sim_time_s},
            {"steps", r.steps},
            {"max_contacts", r.max_contacts},
            {"max_constraints", r.max_constraints},
            {"time_s", r.time_s}};
  if (c.index >= 0) j["index"] = c.index;
  return j;
}

/// --plan: the pick plan's simulated attempt run again in its scenario (pipeline::replay_pick).
int run_sim_plan(const Globals& g, const SimGraspOptions& o) {
  if (!o.object.empty() || !o.hand.empty() || !o.pose.empty() || !o.grasps.empty()) {
    throw InputError("--plan replays a pick plan in its scenario: give no object, --hand, --pose "
                     "or --grasps with it");
  }
  const Deadline deadline = g.deadline(o.budget);
  const std::string& file = o.plan;
  pipeline::PickPlan plan = pipeline::parse_pick_plan(read_regular_file(file, "pick plan"), file);
  // The scenario as `pickplan pick` was given it: from here, else beside the plan.
  std::filesystem::path scenario_path = plan.scenario;
  if (scenario_path.is_relative() && !std::filesystem::exists(scenario_path)) {
    scenario_path = std::filesystem::path(file).parent_path() / scenario_path;
  }
  const auto scenario = pipeline::load_scenario(scenario_path)
                            .with_position(plan.position)
                            .with_hand(plan.gripper);
  plan.replay.budget_s = deadline.remaining_s();
  if (!(plan.replay.budget_s > 0)) throw BudgetExceeded("--budget ran out reading the plan");
  const sim::PickSimResult r = pipeline::replay_pick(scenario, plan.part, plan.replay);
  const bool same = r.success == plan.success && r.failed_phase == plan.failed_phase;
  if (g.json) {
    json out = {{"plan", file},
                {"scenario", scenario_path.string()},
                {"part", plan.part},
                {"position", scenario.position},
                {"gripper", plan.gripper},
                {"part_turn_deg", plan.replay.part_turn_deg},
                {"success", r.success},
                {"timed_out", r.timed_out},
                {"failed_phase", r.failed_phase},
                {"reason", r.reason},
                {"fingers_gripping", r.fingers_gripping},
                {"rise_m", r.rise},
                {"disturbance_m", r.disturbance},
                {"max_translation_m", r.max_translation},
                {"sim_time_s", r.sim_time_s},
                {"steps", r.steps},
                {"time_s", r.time_s},
                {"pipeline", {{"success", plan.success}, {"failed_phase", plan.failed_phase}}},
                {"same_verdict", same}};
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("%s%s%s%s (the pipeline: %s%s%s; %s)\n", r.success ? "picked" : "failed",
                r.failed_phase.empty() ? "" : (" at " + r.failed_phase).c_str(),
                r.reason.empty() ? "" : ": ", r.reason.c_str(), plan.success ? "picked" : "failed",
                plan.failed_phase.empty() ? "" : " at ", plan.failed_phase.c_str(),
                same ? "same verdict" : "a different verdict");
  }
  return r.success ? 0 : 1;
}

int run_sim_grasp(const Globals& g, const SimGraspOptions& o) {
  if (!o.plan.empty()) return run_sim_plan(g, o);
  if (o.object.empty() || o.hand.empty()) {
    throw InputError("give the object mesh and --hand (or --plan PLAN.json)");
  }
  const Deadline deadline = g.deadline(o.budget);  // the whole command, loading included
  if (o.grasps.empty() == o.pose.empty()) {
    throw InputError("give the grasp as --pose \"x y z qx qy qz qw\" or as --grasps FILE.json");
  }
  if (o.index && o.grasps.empty()) throw InputError("--index needs --grasps FILE.json");
  const auto loaded = load_object_mesh(g, o.object, o.unit, deadline);
  const auto h = hand::load_hand_by_name(o.hand);
  std::vector<GraspCase> cases;
  if (!o.grasps.empty()) {
    cases = read_grasp_cases(o.grasps, o.index, h);
  } else {
    GraspCase c;
    c.pose = parse_pose_flag(o.pose);
    c.preshape_q = h.preshape(o.preshape.empty() ? h.default_preshape : o.preshape);
    cases.push_back(c);
  }
  sim::SimObject obj;
  obj.name = o.object;
  obj.mesh = loaded.mesh;
  obj.mass = o.mass;
  obj.density = o.density;
  obj.decomposition.budget_s = std::max(0.1, 0.5 * deadline.remaining_s());
  sim::SimSettings s = o.sim;
  sim::GraspSimulator simulator(h, obj, {}, s);
  if (!o.mjcf_out.empty()) {
    std::ofstream f(o.mjcf_out);
    f << simulator.mjcf();
    if (!f) throw InputError("--mjcf-out " + o.mjcf_out + ": cannot write the file");
  }
  json results = json::array();
  int holds = 0, done = 0;
  bool out_of_time = false;
  for (const auto& c : cases) {
    if (deadline.expired()) {
      out_of_time = true;
      break;
    }
    const auto r = simulator.simulate(c.pose, c.preshape_q, deadline);
    ++done;
    holds += r.holds ? 1 : 0;
    out_of_time = out_of_time || r.timed_out;
    results.push_back(result_json(c, r));
    if (!g.json) {
      std::printf("%s%s  %s%s%s\n", c.index >= 0 ? ("grasp " + std::to_string(c.index) + "  ").c_str() : "",
                  r.holds ? "holds" : "drops", r.failed_phase.c_str(),
                  r.reason.empty() ? "" : ": ", r.reason.c_str());
    }
  }
  const auto& cd = simulator.decomposition();
  if (g.json) {
    json out = {{"object", o.object},
                {"unit", std::string(geometry::to_string(loaded.unit_assumed))},
                {"unit_guessed", loaded.unit_guessed},
                {"size_warning",
                 loaded.size_warning.empty() ? json() : json(loaded.size_warning)},
                {"hand", h.name},
                {"mass_kg", simulator.object_mass()},
                {"decomposition",
                 {{"pieces", cd.pieces.size()},
                  {"volume_error", cd.volume_error},
                  {"time_s", cd.time_s}}},
                {"simulated", done},
                {"holds", holds},
                {"budget_exhausted", out_of_time},
                {"results", results}};
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("%d of %d grasp(s) hold (object %.3f kg, %zu convex pieces, volume error %.2f %%)\n",
                holds, done, simulator.object_mass(), cd.pieces.size(), 100 * cd.volume_error);
  }
  if (out_of_time) return 1;
  return holds == done && done > 0 ? 0 : 1;
}

}  // namespace

void add_sim_commands(CLI::App& app, Globals& g) {
  auto* simg = app.add_subcommand("sim", "verify grasps in physics (MuJoCo)");
  simg->require_subcommand(1);
  auto o = std::make_shared<SimGraspOptions>();
  auto* c = simg->add_subcommand(
      "grasp",
      "close a free-floating hand on a free object, lift and shake it: does the grasp hold?");
  c->add_option("object", o->object, "object mesh (STL, OBJ, PLY, OFF, 3MF, ...); not with --plan");
  c->add_option("--unit", o->unit, "unit of the mesh file (auto, m, mm, cm, in)");
  c->add_option("--hand", o->hand, hand_option_help());
  c->add_option("--plan", o->plan,
                "a pick plan (`pickplan pick SCENARIO --out PLAN.json`): run its simulated "
                "attempt again with the arm in its scenario; the verdict is the pipeline's");
  c->add_option("--pose", o->pose, "TCP pose in the object frame: \"x y z qx qy qz qw\" (m)");
  c->add_option("--preshape", o->preshape, "preshape the hand opens to (with --pose; default: the hand's default_preshape)");
  c->add_option("--grasps", o->grasps,
                "JSON from `pickplan grasps plan --json` / `grasps show --json`: simulate its "
                "grasps");
  c->add_option("--index", o->index, "only this grasp of --grasps (0-based)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--mass", o->mass, "object mass in kg (default: density × mesh volume)")
      ->check(finite_positive("kg"));
  c->add_option("--density", o->density, "object density in kg/m³ (default 1000)")
      ->check(finite_positive("kg/m³"));
  c->add_option("--budget", o->budget, "wall-clock budget for the whole command, s (default 60)")
      ->check(kPositiveSeconds);
  c->add_option("--noslip-iterations", o->sim.noslip_iterations,
                "MuJoCo noslip solver iterations (default 10; 0 is faster, contacts creep more)")
      ->check(CLI::Range(0, 1000));
  c->add_option("--timestep", o->sim.timestep, "simulation step in s (default and at most 0.002)")
      ->check(CLI::Range(1e-5, 0.002));
  c->add_option("--mjcf-out", o->mjcf_out, "write the generated MuJoCo model (MJCF) here");
  c->add_flag("--json", g.json, "print JSON for machines");
  c->footer(
      "Protocol: close (gravity off), lift 10 cm in 0.5 s, hold 0.5 s, shake ±2 cm at 2 Hz\n"
      "along x, y, z (1 s each), turn ±15° about the approach axis (1 s), hold 0.5 s.\n"
      "Holds: the object's centre of mass stays within 2 cm and 20° in the hand and the\n"
      "gripping fingers still touch it. Exit 0 all hold, 1 some drop (or the budget ran out),\n"
      "2 bad input.\n"
      "With --plan: the pick plan's approach, close, lift and hold with the arm in its\n"
      "scenario (docs/pick.md), the verdict beside the pipeline's; exit 0 picked, 1 failed.\n"
      "Examples:\n"
      "  pickplan sim grasp data/objects/bracket.stl --hand franka_hand \\\n"
      "      --pose \"0 0.01 0.002 1 0 0 0\" --mass 0.05 --json\n"
      "  pickplan grasps plan part.stl --hand franka_hand --json > g.json\n"
      "  pickplan sim grasp part.stl --hand franka_hand --grasps g.json --json\n"
      "  pickplan pick data/scenarios/fdm_unloading.yaml --out plan.json\n"
      "  pickplan sim grasp --plan plan.json --json");
  c->callback([o, &g] { g.exit_code = guarded(g, [&] { return run_sim_grasp(g, *o); }); });
}

}  // namespace pickplan::cli
