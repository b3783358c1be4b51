// `pickplan grasps plan` end to end.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kBracket = fs::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl";

TEST(CliGraspsPlan, PrimitivesPlannerReportsItsPrimitives) {
  // The demo L-bracket: two (or three, the corner) thin boxes, grasped across their 4 mm.
  const auto r = run_cli("grasps plan " + quote(kBracket) +
                         " --hand franka_hand --planner primitives --n 10 --budget 5 --seed 2 "
                         "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["planner"], "primitives");
  EXPECT_EQ(j["distinct_fc"], 10);
  const auto& prims = j["stats"]["primitives"];
  ASSERT_GE(prims.size(), 2u) << j["stats"].dump();
  for (const auto& p : prims) {
    EXPECT_EQ(p["kind"], "box") << p.dump();
    EXPECT_NEAR(std::min({p["size_m"][0].get<double>(), p["size_m"][1].get<double>(),
                          p["size_m"][2].get<double>()}),
                0.004, 0.0005)
        << p.dump();
  }
  EXPECT_GT(j["stats"]["rules"].get<int>(), 0);
}

TEST(CliGraspsPlan, JsonSummaryAndGrasps) {
  const auto r = run_cli("grasps plan " + quote(kBracket) +
                         " --hand franka_hand --planner medial-grid --n 10 --budget 5 --seed 3 "
                         "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  for (const char* k : {"candidates", "force_closure", "fc_ratio", "distinct_fc", "time_s", "seed",
                        "planner", "hand", "grasps", "status", "settings", "stats"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["planner"], "medial-grid");
  EXPECT_EQ(j["hand"], "franka_hand");
  EXPECT_EQ(j["seed"], 3);
  EXPECT_EQ(j["distinct_fc"], 10);
  EXPECT_EQ(j["grasps"].size(), 10u);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_NEAR(j["fc_ratio"].get<double>(),
              j["force_closure"].get<double>() / j["candidates"].get<double>(), 1e-12);
  const auto& g0 = j["grasps"][0];
  EXPECT_TRUE(g0["force_closure"].get<bool>());
  EXPECT_GT(g0["epsilon"].get<double>(), 0);
  EXPECT_TRUE(g0["pose"]["orientation"].contains("w"));
  EXPECT_GE(g0["contacts"].size(), 2u);
  // Ranked: rank 1..n in list order, scores non-increasing, each at most its ε.
  for (std::size_t i = 0; i < j["grasps"].size(); ++i) {
    const auto& g = j["grasps"][i];
    EXPECT_EQ(g["rank"], static_cast<int>(i) + 1);
    EXPECT_LE(g["score"].get<double>(), g["epsilon"].get<double>());
    EXPECT_GT(g["score"].get<double>(), 0);
    if (i > 0) {
      EXPECT_GE(j["grasps"][i - 1]["score"].get<double>(), g["score"].get<double>());
    }
  }
  // Same seed, same grasps (timings aside).
  const auto r2 = run_cli("grasps plan " + quote(kBracket) +
                          " --hand franka_hand --planner medial-grid --n 10 --budget 5 --seed 3 "
                          "--json");
  ASSERT_EQ(r2.exit_code, 0);
  EXPECT_EQ(json::parse(r2.out)["grasps"], j["grasps"]);
}

TEST(CliGraspsPlan, StoresTheRunInTheDatabaseOnce) {
  ScopedTempDir d;
  const auto db = d.path / "grasps.db";
  const std::string cmd = "grasps plan " + quote(kBracket) +
                          " --hand franka_hand --planner antipodal --n 8 --budget 5 --seed 4 "
                          "--db " +
                          quote(db) + " --json";
  auto r = run_cli(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_EQ(j["run_state"], "new");
  EXPECT_EQ(j["distinct_fc"], 8);
  const auto run_id = j["run_id"].get<long>();
  // The same plan again: the finished run is returned, nothing is planned or stored twice.
  r = run_cli(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["run_state"], "finished");
  EXPECT_EQ(j["run_id"].get<long>(), run_id);
  EXPECT_EQ(j["grasp_ids"].size(), 8u);
  r = run_cli("grasps list --db " + quote(db) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["grasps"].size(), 8u);
  // Another seed is another run in the same file.
  r = run_cli("grasps plan " + quote(kBracket) +
              " --hand franka_hand --planner antipodal --n 8 --budget 5 --seed 5 --db " +
              quote(db) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(json::parse(r.out)["run_id"].get<long>(), run_id);
  r = run_cli("grasps list --db " + quote(db) + " --json");
  EXPECT_EQ(json::parse(r.out)["grasps"].size(), 16u);
}

TEST(CliGraspsPlan, HumanOutput) {
  const auto r = run_cli("grasps plan " + quote(kBracket) +
                         " --hand robotiq_2f85 --planner antipodal --n 5 --seed 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("distinct FC     5"), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "");  // no progress line when stderr is not a terminal
}

TEST(CliGraspsPlan, BadInputExitsTwo) {
  ScopedTempDir d;
  auto r = run_cli("grasps plan " + quote(d.path / "missing.stl") +
                   " --hand franka_hand --planner antipodal");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.stl"), std::string::npos) << r.err;
  r = run_cli("grasps plan " + quote(kBracket) + " --hand no_such_hand --planner antipodal");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no_such_hand"), std::string::npos) << r.err;
  r = run_cli("grasps plan " + quote(kBracket) + " --hand franka_hand --planner annealing");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("medial-grid"), std::string::npos) << r.err;
  r = run_cli("grasps plan " + quote(kBracket) + " --hand franka_hand --planner antipodal --n 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--n"), std::string::npos) << r.err;
  r = run_cli("grasps plan " + quote(kBracket) +
              " --hand franka_hand --planner antipodal --n -3 "
              "--json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(json::parse(r.out).contains("error"));
  r = run_cli("grasps plan " + quote(kBracket) + " --planner antipodal");  // --hand missing
  EXPECT_EQ(r.exit_code, 2);
  // An open surface (one square of a box): it encloses no volume (signed volume 0), so no
  // medial axis, not even as an open mesh (docs/planners.md, "Open meshes").
  const auto open = d.path / "open.stl";
  std::ofstream(open) << "solid s\n"
                         "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.03 0 0\n"
                         "vertex 0.03 0.03 0\nendloop\nendfacet\n"
                         "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.03 0.03 0\n"
                         "vertex 0 0.03 0\nendloop\nendfacet\nendsolid s\n";
  r = run_cli("grasps plan " + quote(open) + " --unit m --hand franka_hand --planner medial");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("mesh repair"), std::string::npos) << r.err;
  // The sampling planners run on it; a flat sheet gives no force closure: exit 1.
  r = run_cli("grasps plan " + quote(open) +
              " --unit m --hand franka_hand --planner surface-normal --budget 5 --json");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(json::parse(r.out)["distinct_fc"], 0);
}

TEST(CliGraspsPlan, YcbMustardWithinBudget) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto obj = shared_data() / "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj";
  const auto r = run_cli("grasps plan " + quote(obj) +
                         " --hand franka_hand --planner medial-grid --n 20 --budget 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["distinct_fc"], 20);
  EXPECT_LT(j["time_s"].get<double>(), 3.0);
  EXPECT_GT(j["fc_ratio"].get<double>(), 0.5);
}

// The disk filling up while the database is created or written is bad environment, not an
// internal error: exit 2 saying the disk is full. A 192 KiB tmpfs is filled to levels from
// empty to nearly full, so that the failure hits the database file, its WAL, its -shm index
// and the COMMIT in turn. Mounting needs root: skipped otherwise.
TEST(CliGraspsPlan, DiskFullExitsTwoSayingSo) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root";
  const ScopedTempDir tmp;
  const fs::path disk = tmp.path / "disk";
  fs::create_directories(disk);
  if (std::system(("mount -t tmpfs -o size=192k tmpfs " + quote(disk)).c_str()) != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here (no CAP_SYS_ADMIN)";
  }
  struct Unmount {
    fs::path p;
    ~Unmount() { (void)std::system(("umount -l " + quote(p)).c_str()); }
  } unmount{disk};
  int full = 0;
  for (int fill_kib = 0; fill_kib <= 184; fill_kib += 8) {
    SCOPED_TRACE("filled " + std::to_string(fill_kib) + " KiB");
    for (const auto& e : fs::directory_iterator(disk)) fs::remove(e.path());
    std::ofstream(disk / "fill", std::ios::binary) << std::string(fill_kib * 1024, 'x');
    const auto r = run_cli("grasps plan " + quote(kBracket) +
                           " --hand franka_hand --planner antipodal --n 3 --budget 10 --db " +
                           quote(disk / "g.db"));
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2) << r.exit_code << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    if (r.exit_code == 2) {
      EXPECT_NE(r.err.find("the disk is full"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("free space"), std::string::npos) << r.err;
      ++full;
    }
  }
  EXPECT_GE(full, 3);
}

}  // namespace
}  // namespace pickplan::testing
