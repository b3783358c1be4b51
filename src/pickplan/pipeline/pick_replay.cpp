// Pick plans written with `pickplan pick --out`: read back, and their simulated attempt run again.
#include "pickplan/pipeline/pick.hpp"

#include <nlohmann/json.hpp>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "pickplan/pipeline/detail/pick_simulation.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::pipeline {

namespace {

/// `key` of the plan's JSON object `j`, or an InputError naming the plan and the key.
const nlohmann::json& plan_field(const nlohmann::json& j, const char* key, const std::string& name) {
  if (!j.is_object() || !j.contains(key)) {
    throw InputError(name + ": the plan has no '" + key +
                     "' (write it with `pickplan pick SCENARIO --out FILE`; a pick that "
                     "simulated no grasp has nothing to replay)");
  }
  return j[key];
}

}  // namespace

PickPlan parse_pick_plan(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": not JSON (" + e.what() + ")");
  }
  try {
    PickPlan p;
    p.scenario = plan_field(j, "scenario", name).get<std::string>();
    p.part = plan_field(j, "part", name).get<std::string>();
    p.position = plan_field(j, "position", name).get<std::string>();
    p.gripper = plan_field(j, "gripper", name).get<std::string>();
    p.replay.part_turn_deg = plan_field(j, "part_turn_deg", name).get<int>();
    p.replay.preshape = plan_field(plan_field(j, "grasp", name), "preshape", name).get<std::string>();
    p.replay.approach =
        robot::parse_trajectory_json(plan_field(j, "approach", name).dump(), name + ": approach");
    p.replay.lift = robot::parse_trajectory_json(plan_field(j, "lift", name).dump(), name + ": lift");
    const auto& sim = plan_field(j, "simulation", name);
    p.success = plan_field(sim, "success", name).get<bool>();
    p.failed_phase = plan_field(sim, "failed_phase", name).get<std::string>();
    return p;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": " + e.what());
  }
}

sim::PickSimResult replay_pick(const Scenario& scenario, const std::string& part_name,
                               const PickReplay& plan) {
  const Deadline deadline(plan.budget_s);
  const Scenario s = turned_part(scenario, part_name, plan.part_turn_deg);
  const ScenarioPart& part = s.part(part_name);
  const robot::RobotModel arm = robot::load_urdf(s.urdf);
  const hand::HandModel hand = hand::load_hand_by_name(s.hand);
  const geometry::TriangleMesh mesh = load_part_mesh(part);
  const auto simulator =
      detail::make_simulator(s, part, arm, hand, mesh, std::max(0.05, 0.5 * deadline.remaining_s()));
  sim::PickRequest req;
  req.approach = plan.approach;
  req.lift = plan.lift;
  req.preshape_q = hand.preshape(plan.preshape);
  req.object_pose = resting_pose(s, part, mesh);
  req.budget_s = std::max(1e-3, deadline.remaining_s());
  return simulator->simulate(req);
}

}  // namespace pickplan::pipeline
