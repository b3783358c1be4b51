// RRT-Connect on the MotionBenchMaker problems of ../shared/data (Panda and UR5): every
// problem solved, and every returned path — raw and simplified — re-checked by the exact FCL
// checker at 1/256 rad (8× finer than the planner's 1/32 rad). A sample of problems per scene
// runs by default (PICKPLAN_MOTION_PER_SCENE, default 5); PICKPLAN_MOTION_ALL=1 runs all
// 1,400, PICKPLAN_MOTION_ONLY=scene/id one, PICKPLAN_MOTION_SEED=K with planner seed K
// (default 1). The sphere models come from the cache when a run before made them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <sstream>

#include "motion_test_support.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/motion/benchmark.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"

namespace pickplan::motion {
namespace {

constexpr double kFine = 1.0 / 256;

/// Where the exact checker finds `path` colliding at kFine (empty when free), with what the
/// sphere checker says at that state and how far it is from the planner's 1/32 rad samples.
std::string first_collision(collision::FclChecker& fcl, collision::SphereChecker& sphere,
                            const std::vector<std::vector<double>>& path) {
  for (std::size_t i = 1; i < path.size(); ++i) {
    const auto& a = path[i - 1];
    const auto& b = path[i];
    double len = 0;
    for (std::size_t j = 0; j < a.size(); ++j) len += (b[j] - a[j]) * (b[j] - a[j]);
    len = std::sqrt(len);
    const int n = static_cast<int>(std::ceil(len / kFine)) + 1;
    for (int k = 0; k < n; ++k) {
      const double t = n > 1 ? static_cast<double>(k) / (n - 1) : 0.0;
      std::vector<double> q(a.size());
      for (std::size_t j = 0; j < a.size(); ++j) q[j] = a[j] + t * (b[j] - a[j]);
      const auto contact = fcl.first_contact(q);
      if (contact.first.empty()) continue;
      std::ostringstream os;
      os << "edge " << i << " of " << path.size() - 1 << " (" << len << " rad) at t = " << t
         << ": " << contact.first << " touches " << contact.second
         << "; sphere checker there: " << (sphere.in_collision(q) ? "colliding" : "FREE");
      return os.str();
    }
  }
  return {};
}

void run_robot(const std::string& robot, const std::string& urdf, const std::string& srdf) {
  const auto dir = testing::mbm_dir(robot);
  ASSERT_FALSE(dir.empty()) << "cannot extract the " << robot << " MBM problems";
  const auto pr = load_planning_robot(::pickplan::testing::shared_data() / urdf,
                                      ::pickplan::testing::shared_data() / srdf);
  auto problems = find_bench_problems(dir, pr.model.name);
  ASSERT_EQ(problems.size(), 700u);
  const bool all = std::getenv("PICKPLAN_MOTION_ALL") != nullptr;
  collision::SphereCheckerSettings ss;
  ss.grid_cell = 0;
  collision::SphereChecker sphere(pr.model, pr.spheres, {}, pr.acm, ss);
  collision::FclChecker fcl(pr.model, pr.links, {});
  collision::FclChecker verifier(pr.model, pr.links, {});
  auto planner = make_planner("rrtc");
  std::map<std::string, int> per_scene;
  int checked = 0;
  const char* only = std::getenv("PICKPLAN_MOTION_ONLY");
  const char* per = std::getenv("PICKPLAN_MOTION_PER_SCENE");
  const int every = 100 / std::clamp(per ? std::atoi(per) : 5, 1, 100);
  const char* seed = std::getenv("PICKPLAN_MOTION_SEED");
  for (const auto& p : problems) {
    if (only) {
      if (p.scene + "/" + p.id != only) continue;
    } else if (!all && per_scene[p.scene]++ % every != 0) {
      continue;
    }
    const auto scene = collision::load_planning_scene(p.scene_file);
    const auto req = collision::load_motion_plan_request(p.request_file, pr.model);
    sphere.set_scene(scene);
    fcl.set_scene(scene);
    verifier.set_scene(scene);
    PlanningContext ctx{&pr.model, &sphere, &fcl};
    MotionRequest mr{req.start, {req.goal}, {}, {}};
    PlannerSettings s;
    s.budget_s = 10;
    s.seed = seed ? std::strtoull(seed, nullptr, 10) : 1;
    const auto r = planner->plan(ctx, mr, s);
    SCOPED_TRACE(robot + " " + p.scene + " " + p.id);
    ASSERT_EQ(r.status, PlanStatus::kSolved) << r.message;
    EXPECT_EQ(first_collision(verifier, sphere, r.path), "") << "raw path";
    const auto sr = planner->simplify(ctx, {}, r.path, {});
    EXPECT_EQ(first_collision(verifier, sphere, sr.path), "") << "simplified path";
    const auto tr = time_parameterize(ctx, {}, sr.path, {});
    std::vector<std::vector<double>> samples;
    for (const auto& pt : tr.trajectory.points) samples.push_back(pt.positions);
    EXPECT_EQ(first_collision(verifier, sphere, samples), "") << "trajectory samples";
    ++checked;
  }
  EXPECT_GE(checked, only ? 0 : 7);
}

TEST(MbmProblems, PandaSolvedAndExactlyFree) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  run_robot("panda", "robots/panda/panda.urdf", "robots/panda/panda.srdf");
}

TEST(MbmProblems, Ur5SolvedAndExactlyFree) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  run_robot("ur5", "robots/ur5/ur5.urdf", "robots/ur5/ur5.srdf");
}

}  // namespace
}  // namespace pickplan::motion
