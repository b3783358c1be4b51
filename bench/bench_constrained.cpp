// Constrained planning on the MotionBenchMaker Panda table_pick scenes: the hand's approach
// axis (panda_hand z) kept within 10° of vertical, pointing down, along the whole motion. Each
// problem's start and goal are re-drawn by closed-form IK so that they satisfy the constraint
// (same hand position and heading, approach turned to vertical; where that collides or is out
// of reach, raised in 5 cm steps up to 30 cm and pulled toward the base in 5 cm steps up to
// 20 cm; the collision-free solution nearest the problem's own configuration). RRT-Connect with the path constraint,
// then simplification and time parameterization through the same constrained checkers; the
// constraint is re-checked at every point of the trajectory (and at 16 states per trajectory
// segment) by plain forward kinematics. Baseline in the same run: the same re-drawn problems
// without the constraint.
//   ./build/release/bench/bench_constrained          (needs ../shared/data/motion/mbm)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/motion/benchmark.hpp"
#include "pickplan/motion/constraint.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"
#include "pickplan/robot/analytic_ik.hpp"

namespace {

using namespace pickplan;
constexpr double kTol = 10 * std::numbers::pi / 180;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int main() {
  const std::filesystem::path shared = PICKPLAN_SHARED_DATA;
  const auto tarball = shared / "motion/mbm/panda_problems.tar.bz2";
  if (!std::filesystem::exists(tarball)) {
    std::printf("needs %s\n", tarball.c_str());
    return 1;
  }
  const auto dir = std::filesystem::temp_directory_path() / "pickplan-bench-constrained";
  std::filesystem::create_directories(dir);
  const std::string cmd = "tar -xjf '" + tarball.string() + "' -C '" + dir.string() + "'";
  if (std::system(cmd.c_str()) != 0) return 1;
  const auto robot = motion::load_planning_robot(shared / "robots/panda/panda.urdf",
                                                 shared / "robots/panda/panda.srdf");
  const auto& m = robot.model;
  const int hand = m.find_link("panda_hand");
  const auto ik = robot::AnalyticIk::make(m, hand);
  motion::OrientationConstraint down;
  down.link = hand;
  down.target.linear() = Eigen::AngleAxisd(std::numbers::pi, robot::Vec3::UnitX()).toRotationMatrix();
  down.tolerance = robot::Vec3(kTol, kTol, 4.0);
  collision::SphereChecker sphere(m, robot.spheres, collision::Scene{}, robot.acm);
  collision::FclChecker fcl(m, robot.links, collision::Scene{});
  robot::RobotData data(m);
  std::vector<double> out(robot::AnalyticIk::kMaxSolutions * m.dof());

  // The configuration nearest q with the hand at its place and heading, pointing down.
  auto redraw = [&](const std::vector<double>& q) -> std::vector<double> {
    robot::forward_kinematics(m, data, q);
    const robot::Pose H = data.link_poses[hand];
    robot::Vec3 x = H.linear().col(0);
    x.z() = 0;
    if (x.norm() < 1e-6) x = robot::Vec3::UnitX();
    x.normalize();
    robot::Pose T = robot::Pose::Identity();
    T.linear().col(2) = -robot::Vec3::UnitZ();
    T.linear().col(0) = x;
    T.linear().col(1) = T.linear().col(2).cross(x);
    T.translation() = H.translation();
    std::vector<double> best;
    double bd = 1e300;
    std::vector<double> seed = q;
    // At the hand's place, else raised in 5 cm steps (up to 30 cm) and pulled toward the base's
    // axis in 5 cm steps (up to 20 cm) until one is free.
    for (int step = 0; step <= 34 && best.empty(); ++step) {
    const int up = step % 7, in = step / 7;
    robot::Vec3 radial = H.translation();
    radial.z() = 0;
    const double r0 = radial.norm();
    if (r0 > 1e-9) radial /= r0;
    T.translation() = H.translation() - std::min(0.05 * in, 0.9 * r0) * radial;
    T.translation().z() = H.translation().z() + 0.05 * up;
    for (int k = 0; k <= 56; ++k) {
      seed[6] = k == 0 ? q[6] : -2.8 + 0.1 * (k - 1);
      const int n = ik->solve(T, seed, out);
      for (int i = 0; i < n; ++i) {
        std::vector<double> c(out.begin() + i * m.dof(), out.begin() + (i + 1) * m.dof());
        if (sphere.in_collision(c) && fcl.in_collision(c)) continue;
        double d = 0;
        for (int j = 0; j < m.dof(); ++j) d += (c[j] - q[j]) * (c[j] - q[j]);
        if (d < bd) bd = d, best = c;
      }
    }
    }
    if (std::getenv("PICKPLAN_BENCH_DEBUG"))
      std::printf("redraw: hand at %.3f %.3f %.3f, best %s\n", H.translation().x(),
                  H.translation().y(), H.translation().z(), best.empty() ? "none" : "found");
    return best;
  };

  const auto problems = motion::find_bench_problems(dir, m.name);
  const auto active = motion::group_active_joints(robot, "panda_arm");
  int n = 0, skipped = 0, solved = 0, base_solved = 0, violations = 0, collisions = 0;
  std::vector<double> ms, total_ms, base_ms;
  for (const auto& p : problems) {
    if (p.scene != "table_pick") continue;
    const auto scene = collision::load_planning_scene(p.scene_file);
    const auto req = collision::load_motion_plan_request(p.request_file, m);
    sphere.set_scene(scene);
    fcl.set_scene(scene);
    motion::MotionRequest mr;
    mr.start = redraw(req.start);
    const auto goal = redraw(req.goal);
    if (mr.start.empty() || goal.empty()) {
      ++skipped;
      continue;
    }
    ++n;
    mr.goals.assign(1, goal);
    mr.active_joints = active;
    motion::PlanningContext plain{&m, &sphere, &fcl};
    motion::PlannerSettings ps;
    ps.budget_s = 1;
    const auto base = motion::make_planner("rrtc")->plan(plain, mr, ps);
    base_ms.push_back(1e3 * base.stats.total_s);
    base_solved += base.status == motion::PlanStatus::kSolved;
    mr.path_constraint = down;
    motion::ConstrainedContext cc(plain, down, active, ps.resolution);
    const auto r = motion::make_planner("rrtc")->plan(cc.context(), mr, ps);
    ms.push_back(1e3 * r.stats.total_s);
    if (r.status != motion::PlanStatus::kSolved) continue;
    ++solved;
    const auto simple = motion::simplify_path(cc.context(), active, r.path, {});
    const auto tp = motion::time_parameterize(cc.context(), active, simple.path);
    total_ms.push_back(1e3 * (r.stats.total_s + simple.time_s + tp.time_s));
    bool bad = false;
    const auto& pts = tp.trajectory.points;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      for (int k = 0; k < (i + 1 < pts.size() ? 16 : 1); ++k) {
        std::vector<double> q = pts[i].positions;
        if (k > 0)
          for (std::size_t j = 0; j < q.size(); ++j)
            q[j] += (pts[i + 1].positions[j] - q[j]) * k / 16.0;
        const robot::Vec3 e = motion::orientation_error(m, data, down, q);
        bad = bad || std::abs(e.x()) > kTol || std::abs(e.y()) > kTol;
      }
    }
    violations += bad;
    collisions += !motion::path_is_free(fcl, simple.path, 1.0 / 256);
  }
  std::printf("table_pick, Panda, hand pointing down within 10° (budget 1 s, seed 0, 1/32 rad)\n\n");
  std::printf("| | problems | solved | median ms | p95 ms | plan+simplify+TP median ms |\n|---|---|---|---|---|---|\n");
  std::printf("| constrained | %d | %d (%.1f %%) | %.3f | %.3f | %.3f |\n", n, solved,
              n ? 100.0 * solved / n : 0.0, quantile(ms, 0.5), quantile(ms, 0.95),
              quantile(total_ms, 0.5));
  std::printf("| unconstrained, same start and goal | %d | %d | %.3f | %.3f | |\n", n, base_solved,
              quantile(base_ms, 0.5), quantile(base_ms, 0.95));
  std::printf("\nratio of medians (constrained / unconstrained): %.1f×; problems without a "
              "free down-pointing start or goal: %d; trajectories leaving the constraint: %d; "
              "simplified paths touching an obstacle at 1/256 rad: %d\n",
              quantile(base_ms, 0.5) > 0 ? quantile(ms, 0.5) / quantile(base_ms, 0.5) : 0.0,
              skipped, violations, collisions);
  std::filesystem::remove_all(dir);
  return 0;
}
