// Motion into a grasp set: the Panda of data/scenarios/panda_table_ycb.yaml reaching for each
// YCB object resting on the table, goals = the medial-grid grasps planned for the Franka hand
// with the table in mind (pipeline::support_plan_settings: no grasp from under it), object
// frame → the TCP link panda_tcp. IK-RRT (goal roots from IK drawn while planning)
// against the baseline in the same run: RRT-Connect after IK of every grasp up front. Both on
// the conservative sphere checker with exact FCL re-checks, 1/32 rad edges; each query's time
// includes its IK. Prints per object: grasps, solved / seeds, median and p95 per planner, the
// ratio of the medians. Then Grasp-RRT, with no grasp set: the object, the hand and the same
// settings (no grasp from under the table); its time includes proposing and evaluating the
// grasp hypotheses, and the grasp planning the other two needed first is given beside it.
//   ./build/release/bench/bench_ik_rrt                      (30 seeds, 100 grasps per object)
//   PICKPLAN_BENCH_SEEDS=10 PICKPLAN_BENCH_GRASPS=50 ./build/release/bench/bench_ik_rrt
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/motion/grasp_rrt.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/pipeline/pick.hpp"
#include "pickplan/pipeline/scenario.hpp"

namespace {

using namespace pickplan;

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

struct Run {
  int solved = 0;
  std::vector<double> ms;
  double median() const { return quantile(0.5); }
  double quantile(double q) const {
    if (ms.empty()) return 0;
    std::vector<double> s = ms;
    std::sort(s.begin(), s.end());
    return s[std::min(s.size() - 1, static_cast<std::size_t>(q * static_cast<double>(s.size())))];
  }
};

}  // namespace

int main() {
  const std::filesystem::path file =
      std::filesystem::path(PICKPLAN_SOURCE_DIR) / "data/scenarios/panda_table_ycb.yaml";
  const int seeds = env_int("PICKPLAN_BENCH_SEEDS", 30);
  const int n_grasps = env_int("PICKPLAN_BENCH_GRASPS", 100);
  const pipeline::Scenario s = pipeline::load_scenario(file);
  const auto robot = motion::load_planning_robot(s.urdf, s.srdf);
  const auto active = motion::group_active_joints(robot, s.group);
  const hand::HandModel hand = hand::load_hand_by_name(s.hand);
  std::vector<double> start(robot.model.dof(), 0.0);
  for (const auto& [name, v] : s.start)
    start[robot.model.joints[robot.model.find_joint(name)].q_index] = v;
  const int tcp = robot.model.find_link(s.tcp_link);
  std::printf("IK-RRT vs RRT-Connect after up-front IK: %s, %d seeds, up to %d medial-grid grasps "
              "per object\n\n",
              file.filename().c_str(), seeds, n_grasps);
  std::printf("| object | grasps | IK-RRT solved | median ms | p95 ms | IK calls (median) | "
              "RRT-Connect + all IK solved | median ms | p95 ms | ratio of medians |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  Run all_ik, all_rrtc;
  struct GraspRow {
    std::string object;
    double grasp_planning_s = 0;
    Run run;
    std::vector<double> hypotheses, epsilon;
  };
  std::vector<GraspRow> grasp_rows;
  for (const auto& part : s.parts) {
    if (!std::filesystem::exists(part.mesh)) {
      std::printf("| %s | (mesh %s missing: needs ../shared/data) |\n", part.name.c_str(),
                  part.mesh.c_str());
      continue;
    }
    const auto mesh = pipeline::load_part_mesh(part);
    const robot::Pose world = s.base.inverse() * pipeline::resting_pose(s, part, mesh);
    grasp::PlanSettings ps = pipeline::support_plan_settings(s, part, hand, world);
    ps.n = n_grasps;
    ps.seed = 1;
    const grasp::ObjectContext octx(mesh);
    const auto planned = grasp::plan_grasps("medial-grid", octx, hand, ps);
    grasp_rows.push_back({part.name, planned.time_s, {}, {}, {}});
    collision::Scene scene;
    for (const auto& f : s.fixtures)
      scene.objects.push_back({f.name, {collision::Shape::box(f.size, s.base.inverse() * f.pose)}});
    scene.objects.push_back(
        {"part", {collision::Shape::triangle_mesh(
                     std::make_shared<const geometry::TriangleMesh>(mesh), world)}});
    collision::SphereChecker sphere(robot.model, robot.spheres, scene, robot.acm);
    collision::FclChecker fcl(robot.model, robot.links, scene);
    motion::PlanningContext ctx{&robot.model, &sphere, &fcl};
    motion::MotionRequest req;
    req.start = start;
    req.active_joints = active;
    req.pose_goals.link = tcp;
    for (const auto& g : planned.grasps) req.pose_goals.poses.push_back(world * g.pose);
    Run ik, rrtc;
    std::vector<double> ik_calls;
    motion::GraspTarget target;
    target.object = &octx;
    target.hand = &hand;
    target.object_pose = world;
    target.tcp_link = tcp;
    target.settings = pipeline::support_plan_settings(s, part, hand, world);
    for (int seed = 0; seed < seeds; ++seed) {
      motion::MotionRequest greq;
      greq.start = start;
      greq.active_joints = active;
      greq.grasp_target = &target;
      motion::PlannerSettings st;
      st.seed = static_cast<std::uint64_t>(seed);
      st.budget_s = 1.0;
      const auto r = motion::make_planner("grasp-rrt")->plan(ctx, greq, st);
      auto& row = grasp_rows.back();
      row.run.ms.push_back(1e3 * r.stats.total_s);
      row.hypotheses.push_back(static_cast<double>(r.stats.grasp_hypotheses));
      if (r.status == motion::PlanStatus::kSolved && r.grasp && r.grasp->quality.force_closure &&
          motion::path_is_free(fcl, r.path, 1.0 / 32)) {
        ++row.run.solved;
        row.epsilon.push_back(r.grasp->quality.epsilon);
      }
    }
    for (int seed = 0; seed < seeds; ++seed) {
      motion::PlannerSettings st;
      st.seed = static_cast<std::uint64_t>(seed);
      st.budget_s = 1.0;
      for (int which = 0; which < 2; ++which) {
        auto planner = motion::make_planner(which == 0 ? "ikrrt" : "rrtc");
        const auto r = planner->plan(ctx, req, st);
        Run& run = which == 0 ? ik : rrtc;
        run.ms.push_back(1e3 * r.stats.total_s);
        if (r.status == motion::PlanStatus::kSolved && motion::path_is_free(fcl, r.path, 1.0 / 32)) ++run.solved;
        if (which == 0) ik_calls.push_back(static_cast<double>(r.stats.ik_calls));
      }
    }
    std::sort(ik_calls.begin(), ik_calls.end());
    std::printf("| %s | %zu | %d/%d | %.3f | %.3f | %.0f | %d/%d | %.3f | %.3f | %.1f× |\n",
                part.name.c_str(), planned.grasps.size(), ik.solved, seeds, ik.median(),
                ik.quantile(0.95), ik_calls.empty() ? 0.0 : ik_calls[ik_calls.size() / 2],
                rrtc.solved, seeds, rrtc.median(), rrtc.quantile(0.95),
                ik.median() > 0 ? rrtc.median() / ik.median() : 0.0);
    all_ik.solved += ik.solved;
    all_rrtc.solved += rrtc.solved;
    all_ik.ms.insert(all_ik.ms.end(), ik.ms.begin(), ik.ms.end());
    all_rrtc.ms.insert(all_rrtc.ms.end(), rrtc.ms.begin(), rrtc.ms.end());
  }
  std::printf("| **all** | | %d/%zu | %.3f | %.3f | | %d/%zu | %.3f | %.3f | %.1f× |\n",
              all_ik.solved, all_ik.ms.size(), all_ik.median(), all_ik.quantile(0.95),
              all_rrtc.solved, all_rrtc.ms.size(), all_rrtc.median(), all_rrtc.quantile(0.95),
              all_ik.median() > 0 ? all_rrtc.median() / all_ik.median() : 0.0);
  std::printf("\nGrasp-RRT (no grasp set), %d seeds, budget 1 s; beside it the medial-grid grasp "
              "planning the two above needed first:\n\n",
              seeds);
  std::printf("| object | solved | median ms | p95 ms | hypotheses (median) | median ε | medial-grid "
              "grasp planning ms |\n|---|---|---|---|---|---|---|\n");
  Run all_g;
  for (auto& g : grasp_rows) {
    std::sort(g.hypotheses.begin(), g.hypotheses.end());
    std::sort(g.epsilon.begin(), g.epsilon.end());
    std::printf("| %s | %d/%d | %.3f | %.3f | %.0f | %.4f | %.1f |\n", g.object.c_str(),
                g.run.solved, seeds, g.run.median(), g.run.quantile(0.95),
                g.hypotheses.empty() ? 0.0 : g.hypotheses[g.hypotheses.size() / 2],
                g.epsilon.empty() ? 0.0 : g.epsilon[g.epsilon.size() / 2],
                1e3 * g.grasp_planning_s);
    all_g.solved += g.run.solved;
    all_g.ms.insert(all_g.ms.end(), g.run.ms.begin(), g.run.ms.end());
  }
  std::printf("| **all** | %d/%zu | %.3f | %.3f | | | |\n", all_g.solved, all_g.ms.size(),
              all_g.median(), all_g.quantile(0.95));
  return 0;
}
