// `pickplan db build` and `pickplan db merge`: a sharded build merged equals a one-process
// build, a killed shard resumes without loss or duplicates, array-job environments pick the
// shard, bad input is exit 2 and a missing object is reported without stopping the build.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "db_build_support.hpp"
#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(CliDbBuild, FourShardsMergedEqualOneProcessAndAMissingFileIsReported) {
  ScopedTempDir d;
  const auto manifest = write_manifest(d.path);
  const auto one = d.path / "one.db";
  auto r = run_cli(build(manifest, one, " --json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;  // the missing file
  auto j = json::parse(r.out);
  EXPECT_EQ(j["manifest_objects"], 9);
  EXPECT_EQ(j["counts"]["planned"], 8) << j.dump(1);
  EXPECT_EQ(j["counts"]["missing"], 1);
  EXPECT_EQ(j["problems"], 1);
  EXPECT_NE(r.err.find("line 8 (" + (d.path / "missing.stl").string() + "): missing"),
            std::string::npos)
      << r.err;
  const auto single = grasps_by_object(one);
  ASSERT_EQ(single.size(), 8u);
  for (const auto& [name, gs] : single) EXPECT_EQ(gs.size(), 12u) << name;
  EXPECT_TRUE(single.contains("bracket_cm") && single.contains("sphere") &&
              single.contains("box_b"));

  // Four shards at once, the objects dealt among them (each exactly once), merged.
  std::vector<std::string> shards;
  for (int i = 0; i < 4; ++i) {
    shards.push_back(cli(build(manifest, d.path / ("s" + std::to_string(i) + ".db"),
                               " --json --shard " + std::to_string(i) + "/4")));
  }
  const auto results = run_parallel(shards);
  std::string inputs;
  std::map<int, int> times_dealt;  // manifest line → shards that planned it
  for (int i = 0; i < 4; ++i) {
    const auto sj = json::parse(results[i].out);
    EXPECT_EQ(sj["shard"], std::to_string(i) + "/4");
    EXPECT_GE(sj["shard_objects"].get<int>(), 1) << "every shard gets work";
    for (const auto& o : sj["objects"]) ++times_dealt[o["line"].get<int>()];
    inputs += quote(d.path / ("s" + std::to_string(i) + ".db")) + " ";
  }
  EXPECT_EQ(times_dealt.size(), 9u);
  for (const auto& [line, n] : times_dealt) EXPECT_EQ(n, 1) << "line " << line;
  const auto merged = d.path / "merged.db";
  r = run_cli("db merge " + inputs + "-o " + quote(merged) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["runs_added"], 8);
  EXPECT_EQ(j["grasps"], 8 * 12);
  EXPECT_EQ(grasps_by_object(merged), single);
  // Merging again adds nothing and changes nothing.
  r = run_cli("db merge " + inputs + "-o " + quote(merged) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["runs_added"], 0);
  EXPECT_EQ(j["runs_present"], 8);
  EXPECT_EQ(j["grasps_added"], 0);
  EXPECT_EQ(grasps_by_object(merged), single);
  // Building again skips every complete object.
  r = run_cli(build(manifest, one, " --json"));
  j = json::parse(r.out);
  EXPECT_EQ(j["counts"]["present"], 8) << j.dump(1);
  EXPECT_EQ(j["grasps_added"], 0);
}

// Four shards writing into one SQLite file at once: nothing lost, nothing twice, no "database
// is locked" reaching the user.
TEST(CliDbBuild, FourShardsIntoOneFileAtOnce) {
  ScopedTempDir d;
  const auto manifest = write_manifest(d.path);
  const auto one = d.path / "one.db";
  (void)run_cli(build(manifest, one));
  const auto shared = d.path / "shared.db";
  std::vector<std::string> shards;
  for (int i = 0; i < 4; ++i) {
    shards.push_back(cli(build(manifest, shared, " --shard " + std::to_string(i) + "/4")));
  }
  for (const auto& r : run_parallel(shards)) {
    EXPECT_LE(r.exit_code, 1) << r.err;  // 1: the shard with the missing file
    EXPECT_EQ(r.err.find("locked"), std::string::npos) << r.err;
  }
  EXPECT_EQ(grasps_by_object(shared), grasps_by_object(one));
}

TEST(CliDbBuild, ArrayJobEnvironmentsPickTheShard) {
  ScopedTempDir d;
  const auto manifest = write_manifest(d.path);
  const auto one = d.path / "one.db";
  (void)run_cli(build(manifest, one));
  // Kubernetes Indexed Job: JOB_COMPLETION_INDEX and --shard-count.
  std::vector<std::string> k8s, slurm;
  for (int i = 0; i < 4; ++i) {
    k8s.push_back("JOB_COMPLETION_INDEX=" + std::to_string(i) + " " +
                  cli(build(manifest, d.path / ("k" + std::to_string(i) + ".db"),
                            " --shard-count 4 --json")));
    // A Slurm array --array=10-16:2 (tasks 10, 12, 14, 16).
    slurm.push_back("SLURM_ARRAY_TASK_ID=" + std::to_string(10 + 2 * i) +
                    " SLURM_ARRAY_TASK_MIN=10 SLURM_ARRAY_TASK_STEP=2 SLURM_ARRAY_TASK_COUNT=4 " +
                    cli(build(manifest, d.path / ("l" + std::to_string(i) + ".db"), " --json")));
  }
  for (const auto& [prefix, commands] : {std::pair{"k", k8s}, std::pair{"l", slurm}}) {
    const auto results = run_parallel(commands);
    std::string inputs;
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(json::parse(results[i].out)["shard"], std::to_string(i) + "/4") << prefix;
      inputs += quote(d.path / (prefix + std::to_string(i) + ".db")) + " ";
    }
    const auto merged = d.path / (std::string(prefix) + ".db");
    ASSERT_EQ(run_cli("db merge " + inputs + "-o " + quote(merged)).exit_code, 0);
    EXPECT_EQ(grasps_by_object(merged), grasps_by_object(one)) << prefix;
  }
  auto r = run_shell("JOB_COMPLETION_INDEX=1 " + cli(build(manifest, d.path / "x.db")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("give --shard-count N"), std::string::npos) << r.err;
  r = run_shell("SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_COUNT=2 " +
                cli(build(manifest, d.path / "x.db")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the shard index must be 0 ... 1"), std::string::npos) << r.err;
}

TEST(CliDbBuild, AKilledShardResumesWithoutLossOrDuplicates) {
  ScopedTempDir d;
  expect_a_killed_build_resumes(d.path, (d.path / "cut.db").string());
}

TEST(CliDbBuild, BadInputExitsTwoNamingTheLine) {
  ScopedTempDir d;
  fs::copy_file(kSrc / "data/objects/bracket.stl", d.path / "bracket.stl");
  const auto m = d.path / "m.txt";
  const auto db = d.path / "g.db";
  const auto expect_bad = [&](const std::string& text, const std::string& message,
                              const std::string& more = "") {
    std::ofstream(m) << text;
    const auto r = run_cli(build(m, db, more));
    EXPECT_EQ(r.exit_code, 2) << text << more;
    EXPECT_NE(r.err.find(message), std::string::npos) << text << more << "\n" << r.err;
  };
  expect_bad("bracket.stl mm a extra\n", "m.txt:1: 4 columns; a line is `PATH [UNIT] [ID]`");
  expect_bad("# c\nbracket.stl furlong\n", "m.txt:2: unit 'furlong'");
  expect_bad("bracket.stl mm a\nbracket.stl cm a\n", "m.txt:2: id 'a' is already used on line 1");
  expect_bad("bracket.stl mm a/b\n", "m.txt:1: id 'a/b': use 1 ... 128 characters");
  expect_bad("\"bracket.stl mm\n", "m.txt:1: the quote that starts at column 1 is not closed");
  expect_bad("# only comments\n\n", "the manifest lists no object");
  expect_bad("bracket.stl\n", "--shard 4/4: the shard index must be 0 ... 3", " --shard 4/4");
  expect_bad("bracket.stl\n", "--shard 1/0: the shard count N must be at least 1", " --shard 1/0");
  expect_bad("bracket.stl\n", "--shard x: give I/N", " --shard x");
  // A PostgreSQL server that does not answer (port 1): exit 2 naming it.
  auto r = run_cli("db build --manifest " + quote(m) + kBuildArgs +
                   " --db postgresql://127.0.0.1:1/grasps");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("postgresql://127.0.0.1:1/grasps: cannot connect to the PostgreSQL server"),
            std::string::npos)
      << r.err;
  r = run_cli(build(d.path / "none.txt", db));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none.txt"), std::string::npos) << r.err;
  r = run_cli("db build --manifest " + quote(m) + " --hand franka_hand --planner nope --db " +
              quote(db));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(db)) << "nothing is created for a bad request";
  // A file the mesh loader rejects is reported as failed; the build goes on.
  std::ofstream(d.path / "junk.stl") << "solid x\nthis is not an STL\n";
  std::ofstream(m) << "junk.stl\nbracket.stl mm\n";
  r = run_cli(build(m, db, " --json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["counts"]["failed"], 1) << j.dump(1);
  EXPECT_EQ(j["counts"]["planned"], 1);
}

TEST(CliDbMerge, RefusesItsOutputAsAnInputAndKeepsWhatTheOutputHolds) {
  ScopedTempDir d;
  const auto manifest = write_manifest(d.path);
  const auto a = d.path / "a.db", b = d.path / "b.db";
  (void)run_cli(build(manifest, a, " --shard 0/2"));
  (void)run_cli(build(manifest, b, " --shard 1/2"));
  const auto before = grasps_by_object(a);
  auto r = run_cli("db merge " + quote(a) + " " + quote(b) + " -o " + quote(a));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is both an input and the output"), std::string::npos) << r.err;
  EXPECT_EQ(grasps_by_object(a), before);
  // Merging b into a keeps a's grasps and adds b's.
  r = run_cli("db merge " + quote(b) + " -o " + quote(a) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto after = grasps_by_object(a);
  for (const auto& [k, v] : before) EXPECT_EQ(after.at(k), v) << k;
  for (const auto& [k, v] : grasps_by_object(b)) EXPECT_EQ(after.at(k), v) << k;
  std::ofstream(d.path / "junk.db") << "not a database";
  r = run_cli("db merge " + quote(d.path / "junk.db") + " -o " + quote(d.path / "c.db"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(d.path / "c.db"));
}

}  // namespace
}  // namespace pickplan::testing
