// `pickplan pick`: plan a pick in a scenario and verify it in physics.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "json_output.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/log.hpp"
#include "pickplan/pipeline/bench_pick.hpp"
#include "pickplan/pipeline/pick.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct PickOptions {
  std::string scenario, object, out, position, gripper, mjcf_out;
  pipeline::PickSettings settings;
};

json trajectory_json(const robot::JointTrajectory& t) {
  json points = json::array();
  for (const auto& p : t.points) {
    points.push_back({{"positions", p.positions},
                      {"velocities", p.velocities},
                      {"accelerations", p.accelerations},
                      {"time_from_start", p.time_from_start}});
  }
  return {{"joint_names", t.joint_names}, {"points", points}};
}

json result_json(const pipeline::PickResult& r, const std::string& scenario,
                 const std::string& position, const std::string& gripper) {
  const auto& T = r.timings;
  const auto& C = r.counts;
  json j = {{"scenario", scenario},
            {"part", r.part},
            {"position", position},
            {"gripper", gripper},
            {"status", std::string(pipeline::to_string(r.status))},
            {"message", r.message},
            {"seed", r.seed},
            {"part_turn_deg", r.part_turn_deg},
            {"counts",
             {{"grasps", C.grasps},
              {"tried", C.tried},
              {"below_support", C.below_support},
              {"turned_miss", C.turned_miss},
              {"no_ik", C.no_ik},
              {"collides", C.collides},
              {"no_motion", C.no_motion},
              {"sim_failed", C.sim_failed}}},
            {"timing",
             {{"load_s", T.load_s},
              {"grasp_s", T.grasp_s},
              {"ik_s", T.ik_s},
              {"motion_s", T.motion_s},
              {"sim_s", T.sim_s},
              {"total_s", T.total_s}}}};
  if (r.grasp_rank > 0) {
    j["grasp"] = {{"rank", r.grasp_rank},
                  {"pose", pose_json(r.grasp.pose)},
                  {"epsilon", r.grasp.quality.epsilon},
                  {"force_closure", r.grasp.quality.force_closure},
                  {"turn_deg", r.grasp_turn_deg},
                  {"preshape", r.grasp.preshape},
                  {"planner", r.grasp.planner}};
    j["configurations"] = {{"grasp", r.grasp_q}, {"pregrasp", r.pregrasp_q}, {"lift", r.lift_q}};
    j["trajectory"] = {{"approach_s", r.approach.duration()},
                       {"approach_points", r.approach.points.size()},
                       {"lift_s", r.lift.duration()}};
    j["simulation"] = {{"success", r.sim.success},
                       {"failed_phase", r.sim.failed_phase},
                       {"reason", r.sim.reason},
                       {"rise_m", r.sim.rise},
                       {"disturbance_m", r.sim.disturbance},
                       {"max_translation_m", r.sim.max_translation},
                       {"sim_time_s", r.sim.sim_time_s},
                       {"max_contacts", r.sim.max_contacts},
                       {"max_constraints", r.sim.max_constraints},
                       {"time_s", r.sim.time_s}};
  }
  return j;
}

int run_pick(const Globals& g, const PickOptions& o) {
  auto scenario = pipeline::load_scenario(o.scenario);
  if (!o.position.empty()) scenario = scenario.with_position(o.position);
  if (!o.gripper.empty()) scenario = scenario.with_hand(o.gripper);
  const std::string part = o.object.empty() ? scenario.parts.front().name : o.object;
  // --budget covers the whole command: what starting and reading the scenario took is spent.
  auto settings = o.settings;
  settings.keep_mjcf = !o.mjcf_out.empty();
  settings.budget_s -= g.elapsed_s();
  if (!(settings.budget_s > 0))
    throw BudgetExceeded(o.scenario + ": the budget ran out reading the scenario; give a larger "
                         "--budget");
  const auto r = pipeline::plan_pick(scenario, part, settings);
  json j = result_json(r, o.scenario, scenario.position,
                       std::filesystem::path(scenario.hand).stem().string());
  if (!o.out.empty()) {
    json full = j;
    full["approach"] = trajectory_json(r.approach);
    full["lift"] = trajectory_json(r.lift);
    std::ofstream f(o.out);
    f << full.dump(2) << "\n";
    if (!f) throw InputError("--out " + o.out + ": cannot write the file");
  }
  if (!o.mjcf_out.empty()) {
    if (r.mjcf.empty()) {
      log::warn("--mjcf-out " + o.mjcf_out + ": the pick stopped before its model was built; "
                "nothing written");
    } else {
      std::ofstream f(o.mjcf_out);
      f << r.mjcf;
      if (!f) throw InputError("--mjcf-out " + o.mjcf_out + ": cannot write the file");
    }
  }
  if (g.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("pick %s from %s%s%s with %s: %s\n  %s\n", part.c_str(), scenario.name.c_str(),
                scenario.position.empty() ? "" : ", arm ", scenario.position.c_str(),
                j["gripper"].get<std::string>().c_str(),
                std::string(pipeline::to_string(r.status)).c_str(), r.message.c_str());
    if (r.grasp_rank > 0) {
      // Joint-space length of a trajectory: the sum of its segments' Euclidean lengths.
      auto length = [](const robot::JointTrajectory& t) {
        double l = 0;
        for (std::size_t i = 1; i < t.points.size(); ++i) {
          double d2 = 0;
          for (std::size_t k = 0; k < t.points[i].positions.size(); ++k) {
            const double d = t.points[i].positions[k] - t.points[i - 1].positions[k];
            d2 += d * d;
          }
          l += std::sqrt(d2);
        }
        return l;
      };
      char quality[96];
      if (r.grasp.quality.force_closure) {
        std::snprintf(quality, sizeof quality, "ε %.4f", r.grasp.quality.epsilon);
      } else {
        std::snprintf(quality, sizeof quality, "not force closure as the arm turns it");
      }
      std::printf("  grasp rank %d (%s, %s, arm's turn %.0f°), part turned %d°, part rose %.1f mm\n",
                  r.grasp_rank, r.grasp.planner.c_str(), quality, r.grasp_turn_deg,
                  r.part_turn_deg, 1000 * r.sim.rise);
      std::printf("  trajectory: approach %.2f s (%zu points, %.2f rad), lift %.2f s (%zu points, "
                  "%.2f rad)\n",
                  r.approach.duration(), r.approach.points.size(), length(r.approach),
                  r.lift.duration(), r.lift.points.size(), length(r.lift));
    }
    const auto& T = r.timings;
    std::printf("  time %.3f s: load %.3f, grasps %.3f, IK %.3f, motion %.3f, simulation %.3f\n",
                T.total_s, T.load_s, T.grasp_s, T.ik_s, T.motion_s, T.sim_s);
  }
  return r.status == pipeline::PickStatus::kSuccess ? 0 : 1;
}

struct BenchPickOptions {
  std::string scenario;
  pipeline::PickBenchSettings settings;
};

std::string ert_text(double s) {
  if (s < 0) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", s);
  return buf;
}

/// CAROL's tables: per gripper, parts down, arm positions across; ESP, then ERT.
void print_tables(const pipeline::PickBenchResult& r) {
  std::vector<std::string> grippers, positions, parts;
  auto add = [](std::vector<std::string>& v, const std::string& x) {
    if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
  };
  for (const auto& c : r.cells) {
    add(grippers, c.gripper);
    add(positions, c.position);
    add(parts, c.part);
  }
  for (const char* what : {"ESP (successful runs / runs)", "ERT (mean time of a successful run)"}) {
    const bool esp = what[1] == 'S';
    std::printf("\n%s\n", what);
    for (const auto& g : grippers) {
      std::printf("  %-16s", g.c_str());
      for (const auto& p : positions) std::printf(" %12s", p.empty() ? "-" : p.c_str());
      std::printf("\n");
      for (const auto& part : parts) {
        std::printf("  %-16s", part.c_str());
        for (const auto& p : positions) {
          for (const auto& c : r.cells) {
            if (c.gripper != g || c.position != p || c.part != part) continue;
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.0f %% (%d/%d)", 100 * c.esp, c.successes, c.runs);
            if (esp && c.feasible == 0) std::snprintf(buf, sizeof buf, "infeasible");
            std::printf(" %12s", esp ? buf : ert_text(c.ert_s).c_str());
          }
        }
        std::printf("\n");
      }
    }
  }
  bool header = false;
  for (const auto& c : r.cells) {
    if (c.successes == c.runs) continue;
    if (!header) std::printf("\ncells with failed runs\n");
    header = true;
    std::printf("  %s / %s / %s: %s\n", c.part.c_str(), c.position.empty() ? "-" : c.position.c_str(),
                c.gripper.c_str(), c.reason.c_str());
    if (c.checked) {
      std::printf("    exhaustive check (%.1f s): %s\n", c.feasibility.time_s,
                  c.feasibility.reason.c_str());
    }
  }
}

int run_bench_pick(const Globals& g, const BenchPickOptions& o) {
  const auto scenario = pipeline::load_scenario(o.scenario);
  const auto r = pipeline::run_pick_benchmark(scenario, o.settings);
  if (g.json) {
    json out = json::parse(pipeline::to_json(r));
    out.update({{"runs", o.settings.runs},
                {"budget_s", o.settings.pick.budget_s},
                {"seed", o.settings.seed}});
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("%s: %zu cells x %d runs, budget %.1f s per run, %.1f s in all\n",
                r.scenario.c_str(), r.cells.size(), o.settings.runs, o.settings.pick.budget_s,
                r.time_s);
    double prep = 0;
    for (const auto& p : r.prepared) prep += p.time_s;
    std::printf("per-part preparation before the runs (convex decomposition, disk cache): %.1f s\n",
                prep);
    print_tables(r);
  }
  for (const auto& c : r.cells) {
    if (c.successes < c.runs) return 1;
  }
  return 0;
}

}  // namespace

void add_pick_commands(CLI::App& app, Globals& g) {
  auto o = std::make_shared<PickOptions>();
  auto* c = app.add_subcommand(
      "pick", "plan a pick in a scenario (grasp, reach, motion) and verify it in physics");
  c->add_option("scenario", o->scenario, "scenario YAML (docs/pick.md), e.g. data/scenarios/...")
      ->required();
  c->add_option("--object", o->object, "part to pick (default: the scenario's first)");
  c->add_option("--position", o->position,
                "where the arm stands: one of the scenario's robot.positions (default: the first)");
  c->add_option("--gripper", o->gripper, "hand to mount: one of the scenario's hands (default: the first)");
  c->add_option("--budget", o->settings.budget_s, "wall-clock budget for the whole pick, s")
      ->check(kPositiveSeconds);
  c->add_option("--seed", o->settings.seed, "seed of the grasp and motion planners")
      ->check(kUnsignedInteger);
  c->add_option("--grasp-planner", o->settings.grasp_planner, "grasp planner, or auto (default): medial-grid topped up by antipodal");
  c->add_option("--grasps", o->settings.grasps, "reachable force-closure grasps to plan per batch (default 10)")
      ->check(CLI::PositiveNumber);
  c->add_option("--out", o->out, "write the plan (grasp, configurations, trajectories) as JSON");
  c->add_option("--mjcf-out", o->mjcf_out,
                "write the MuJoCo model of the scene (arm, hand, part, fixtures) as MJCF");
  c->add_flag("--json", g.json, "print JSON for machines");
  c->footer(
      "Statuses: success (the simulation lifted the part), ungraspable, unreachable, failed,\n"
      "timeout. Exit 0 success, 1 any other status, 2 bad input.\n"
      "Example:\n"
      "  pickplan pick data/scenarios/panda_table_pick.yaml --json --out plan.json");
  c->callback([o, &g] { g.exit_code = guarded(g, [&] { return run_pick(g, *o); }); });

  auto* bench = app.get_subcommand("bench");
  auto b = std::make_shared<BenchPickOptions>();
  auto* bp = bench->add_subcommand(
      "pick", "budgeted pick runs over a scenario's cells (part x position x gripper): ESP, ERT");
  bp->add_option("scenario", b->scenario, "scenario YAML")->required();
  bp->add_option("--runs", b->settings.runs, "runs per cell (default 30)")->check(CLI::PositiveNumber);
  bp->add_option("--budget", b->settings.pick.budget_s, "budget per run, s (default 20)")
      ->check(kPositiveSeconds);
  bp->add_option("--seed", b->settings.seed, "seed of the first run (run k uses seed + k)")
      ->check(kUnsignedInteger);
  bp->add_option("--object", b->settings.parts, "only these parts (repeatable)");
  bp->add_option("--position", b->settings.positions, "only these arm positions (repeatable)");
  bp->add_option("--gripper", b->settings.grippers, "only these grippers (repeatable)");
  bp->add_flag("!--no-feasibility-check", b->settings.check_infeasible,
               "skip the exhaustive reachability check on cells where no run succeeded");
  bp->add_option("--check-grasps", b->settings.feasibility.grasps_per_planner,
                 "distinct force-closure grasps per planner in the exhaustive check, each examined "
                 "at every part turn (default 1000)")
      ->check(CLI::PositiveNumber);
  bp->add_option("--check-budget", b->settings.feasibility.budget_s,
                 "budget of the exhaustive check per cell, s (default 600)")
      ->check(kPositiveSeconds);
  bp->add_flag("--json", g.json, "print JSON for machines");
  bp->footer(
      "ESP = successful runs / runs; ERT = mean wall time of the successful runs, each timed\n"
      "from reading the scenario to the verified plan. A cell without a success is reported\n"
      "with feasible: null (not claimed infeasible). Exit 0 when every run of every cell\n"
      "succeeded, 1 otherwise, 2 bad input.\n"
      "Example:\n  pickplan bench pick data/scenarios/fdm_unloading.yaml --runs 5");
  bp->callback([b, &g] { g.exit_code = guarded(g, [&] { return run_bench_pick(g, *b); }); });
}

}  // namespace pickplan::cli
