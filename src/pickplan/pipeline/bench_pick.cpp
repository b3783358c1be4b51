#include "pickplan/pipeline/bench_pick.hpp"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pickplan/core/deadline.hpp"

namespace pickplan::pipeline {

namespace {

/// `settings.runs` budgeted picks of one cell.
PickCell run_cell(const Scenario& scenario, const std::string& part, const std::string& position,
                  const std::string& gripper, const PickBenchSettings& settings) {
  PickCell cell;
  cell.part = part;
  cell.position = position;
  cell.gripper = gripper;
  double success_time = 0;
  for (int k = 0; k < settings.runs; ++k) {
    PickSettings ps = settings.pick;
    ps.seed = settings.seed + static_cast<std::uint64_t>(k);
    Stopwatch run_clock;
    const PickResult r = plan_pick(scenario, part, ps);
    const double t = run_clock.seconds();
    ++cell.runs;
    cell.mean.load_s += r.timings.load_s;
    cell.mean.grasp_s += r.timings.grasp_s;
    cell.mean.ik_s += r.timings.ik_s;
    cell.mean.motion_s += r.timings.motion_s;
    cell.mean.sim_s += r.timings.sim_s;
    cell.mean.total_s += t;
    if (r.status == PickStatus::kSuccess) {
      ++cell.successes;
      if (r.part_turn_deg != 0) ++cell.turned_successes;
      success_time += t;
    } else {
      cell.reason = std::string(to_string(r.status)) + ": " + r.message;
    }
  }
  const double n = std::max(1, cell.runs);
  for (double* x : {&cell.mean.load_s, &cell.mean.grasp_s, &cell.mean.ik_s, &cell.mean.motion_s,
                    &cell.mean.sim_s, &cell.mean.total_s}) {
    *x /= n;
  }
  cell.esp = cell.runs > 0 ? static_cast<double>(cell.successes) / cell.runs : 0.0;
  cell.ert_s = cell.successes > 0 ? success_time / cell.successes : -1.0;
  if (cell.successes > 0) {
    cell.feasible = 1;
  } else if (settings.check_infeasible) {
    FeasibilitySettings fs = settings.feasibility;
    fs.pick = settings.pick;
    fs.seed = settings.seed;
    cell.feasibility = check_feasibility(scenario, part, fs);
    cell.checked = true;
    cell.feasible = cell.feasibility.feasible;
  }
  return cell;
}

}  // namespace

PickBenchResult run_pick_benchmark(const Scenario& scenario, const PickBenchSettings& settings) {
  Stopwatch clock;
  PickBenchResult out;
  out.scenario = scenario.file.string();
  std::vector<std::string> parts = settings.parts, positions = settings.positions,
                           grippers = settings.grippers;
  if (parts.empty()) {
    for (const auto& p : scenario.parts) parts.push_back(p.name);
  }
  if (positions.empty()) {
    for (const auto& [name, pose] : scenario.positions) positions.push_back(name);
    if (positions.empty()) positions.push_back("");
  }
  if (grippers.empty()) {
    for (const auto& h : scenario.hands) grippers.push_back(std::filesystem::path(h).stem().string());
  }
  for (const auto& part : parts) {
    scenario.part(part);  // throws for an unknown part
    out.prepared.push_back({part, prepare_part_cache(scenario, part)});
    for (const auto& position : positions) {
      const Scenario at = position.empty() ? scenario : scenario.with_position(position);
      for (const auto& gripper : grippers) {
        out.cells.push_back(run_cell(at.with_hand(gripper), part, position, gripper, settings));
      }
    }
  }
  out.time_s = clock.seconds();
  return out;
}

std::string to_json(const PickBenchResult& r) {
  using nlohmann::json;
  json cells = json::array();
  for (const auto& c : r.cells) {
    json j = {{"object", c.part},
              {"position", c.position},
              {"gripper", c.gripper},
              {"feasible", c.feasible < 0 ? json(nullptr) : json(c.feasible == 1)},
              {"reason", c.reason},
              {"runs", c.runs},
              {"successes", c.successes},
              {"esp", c.esp},
              {"ert_s", c.ert_s < 0 ? json(nullptr) : json(c.ert_s)},
              {"rotated", c.turned_successes > 0},
              {"rotated_successes", c.turned_successes},
              {"mean_time",
               {{"load_s", c.mean.load_s},
                {"grasp_s", c.mean.grasp_s},
                {"ik_s", c.mean.ik_s},
                {"motion_s", c.mean.motion_s},
                {"sim_s", c.mean.sim_s},
                {"total_s", c.mean.total_s}}}};
    if (c.checked) {
      json per = json::array();
      for (const auto& f : c.feasibility.checked) {
        json e = {{"planner", f.planner}, {"turn_deg", f.turn_deg}};
        if (!f.skipped.empty()) {
          e["skipped"] = f.skipped;
        } else {
          e.update({{"candidates", f.candidates},
                    {"grasps", f.grasps},
                    {"below_support", f.below_support},
                    {"turned_miss", f.turned_miss},
                    {"no_ik", f.no_ik},
                    {"collides", f.collides},
                    {"reachable", f.reachable}});
        }
        per.push_back(e);
      }
      j["feasibility_check"] = {{"result", c.feasibility.feasible == 1   ? "feasible"
                                           : c.feasibility.feasible == 0 ? "infeasible"
                                                                         : "undecided"},
                                {"reason", c.feasibility.reason},
                                {"grasps", c.feasibility.grasps},
                                {"reachable", c.feasibility.reachable},
                                {"time_s", c.feasibility.time_s},
                                {"checked", per}};
    }
    cells.push_back(j);
  }
  json prepared = json::array();
  for (const auto& p : r.prepared) prepared.push_back({{"object", p.part}, {"time_s", p.time_s}});
  return json{{"scenario", r.scenario}, {"prepared", prepared}, {"cells", cells}, {"time_s", r.time_s}}
      .dump();
}

}  // namespace pickplan::pipeline
