// RRT-Connect on the MotionBenchMaker problems of ../shared/data (Panda and UR5): every
// problem solved, and every returned path — raw and simplified — re-checked by the exact FCL
// checker at a fine step (8× and, for certified paths, 16× finer than the planner's 1/32
// rad). A sample of problems per scene runs by default (PICKPLAN_MOTION_PER_SCENE, default 5);
// PICKPLAN_MOTION_ALL=1 runs all 1,400, PICKPLAN_MOTION_ONLY=scene/id one,
// PICKPLAN_MOTION_SEED=K with planner seed K (default 1; the certified tests: 0).
// PICKPLAN_MOTION_CERTIFY=0 runs the certified tests without certification (to show that
// they then fail). The sphere models come from the cache when a run before made them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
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
constexpr double kFiner = 1.0 / 512;

/// Where the exact checker finds `path` colliding at kFine (empty when free), with what the
/// sphere checker says at that state and how far it is from the planner's 1/32 rad samples.
std::string first_collision(collision::FclChecker& fcl, collision::SphereChecker& sphere,
                            const std::vector<std::vector<double>>& path, double fine = kFine) {
  for (std::size_t i = 1; i < path.size(); ++i) {
    const auto& a = path[i - 1];
    const auto& b = path[i];
    double len = 0;
    for (std::size_t j = 0; j < a.size(); ++j) len += (b[j] - a[j]) * (b[j] - a[j]);
    len = std::sqrt(len);
    const int n = static_cast<int>(std::ceil(len / fine)) + 1;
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

/// Problems whose paths graze an obstacle between two 1/32 rad states with seed 0 when edges
/// are not certified (PICKPLAN_MOTION_ALL=1 PICKPLAN_MOTION_SEED=0 on the MbmProblems tests):
/// the certified tests always run them.
const std::vector<std::string> kGrazingWithSeed0 = {
    "panda:table_under_pick/0042", "ur5:bookshelf_small/0047", "ur5:bookshelf_small/0059",
    "ur5:bookshelf_thin/0034"};

struct Run {
  bool certify = false;  ///< certified edges (planner and simplifier)
  bool grazing = false;  ///< kGrazingWithSeed0 on top of the sample
  std::uint64_t seed = 1;
  double fine = kFine;
};

void run_robot(const std::string& robot, const std::string& urdf, const std::string& srdf,
               Run run = {}) {
  const auto dir = testing::mbm_dir(robot);
  ASSERT_FALSE(dir.empty()) << "cannot extract the " << robot << " MBM problems";
  const auto pr = load_planning_robot(::pickplan::testing::shared_data() / urdf,
                                      ::pickplan::testing::shared_data() / srdf);
  int cut = 0;
  for (const auto& t : pr.spheres.pair_tables) cut += t.wall_clock_cut;
  std::printf("%s: sphere model %s in %.1f s, %zu pair tables (%d cut by the wall clock)\n",
              robot.c_str(), pr.spheres_from_cache ? "from the cache" : "generated", pr.spheres_s,
              pr.spheres.pair_tables.size(), cut);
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
  std::size_t edges = 0, certified = 0;
  for (const auto& p : problems) {
    const std::string name = p.scene + "/" + p.id;
    const bool grazing = run.grazing && std::find(kGrazingWithSeed0.begin(),
                                                  kGrazingWithSeed0.end(), robot + ":" + name) !=
                                            kGrazingWithSeed0.end();
    if (only) {
      if (name != only) continue;
    } else if (!all && per_scene[p.scene]++ % every != 0 && !grazing) {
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
    // Certified: 30 s, for the UR5's goals inside the sphere margin, whose last edges the slow
    // FCL fallback proves (seconds on a loaded machine).
    s.budget_s = run.certify ? 30 : 10;
    s.seed = seed ? std::strtoull(seed, nullptr, 10) : run.seed;
    s.certify_edges = run.certify;
    const auto r = planner->plan(ctx, mr, s);
    SCOPED_TRACE(robot + " " + p.scene + " " + p.id);
    ASSERT_EQ(r.status, PlanStatus::kSolved)
        << r.message << " (" << r.stats.nodes << " nodes, " << r.stats.iterations
        << " iterations, " << r.stats.edges_certified << " edges certified, "
        << r.stats.certify_failures << " not, " << r.stats.certify_states
        << " clearances, " << r.stats.exact_rechecks << " exact re-checks)";
    EXPECT_EQ(first_collision(verifier, sphere, r.path, run.fine), "") << "raw path";
    SimplifySettings simplify;
    simplify.certify_edges = run.certify;
    const auto sr = planner->simplify(ctx, {}, r.path, simplify);
    EXPECT_EQ(first_collision(verifier, sphere, sr.path, run.fine), "") << "simplified path";
    if (run.certify) {
      // Every edge of the raw path was proved.
      EXPECT_GE(r.stats.edges_certified, r.path.size() - 1);
      edges += r.path.size() - 1;
      certified += r.stats.edges_certified;
    }
    const auto tr = time_parameterize(ctx, {}, sr.path, {});
    std::vector<std::vector<double>> samples;
    for (const auto& pt : tr.trajectory.points) samples.push_back(pt.positions);
    EXPECT_EQ(first_collision(verifier, sphere, samples), "") << "trajectory samples";
    ++checked;
  }
  EXPECT_GE(checked, only ? 0 : 7);
  if (run.certify)
    std::printf("%s: %d problems, %zu raw path edges, %zu edges certified\n", robot.c_str(),
                checked, edges, certified);
}

Run certified_run() {
  const char* c = std::getenv("PICKPLAN_MOTION_CERTIFY");
  return {!(c && std::string(c) == "0"), true, 0, kFiner};
}

TEST(MbmProblems, PandaSolvedAndExactlyFree) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  run_robot("panda", "robots/panda/panda.urdf", "robots/panda/panda.srdf");
}

TEST(MbmProblems, Ur5SolvedAndExactlyFree) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  run_robot("ur5", "robots/ur5/ur5.urdf", "robots/ur5/ur5.srdf");
}

TEST(MbmProblems, PandaCertifiedPathsExactlyFreeAtAFinerStep) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  run_robot("panda", "robots/panda/panda.urdf", "robots/panda/panda.srdf", certified_run());
}

TEST(MbmProblems, Ur5CertifiedPathsExactlyFreeAtAFinerStep) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  run_robot("ur5", "robots/ur5/ur5.urdf", "robots/ur5/ur5.srdf", certified_run());
}

}  // namespace
}  // namespace pickplan::motion
