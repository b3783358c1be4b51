#pragma once
// What the `db build` tests share: a manifest of shipped and generated parts, the grasps of a
// database object by object, commands run at once.
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "test_support.hpp"

namespace pickplan::testing {

inline const std::string kBuildArgs = " --hand franka_hand --planner antipodal --n 12 --seed 5";

/// Objects the project ships or generates: the bracket at two scales, analytic shapes at
/// several sizes, and one line (7) naming a file that does not exist. 9 object lines.
inline std::filesystem::path write_manifest(const std::filesystem::path& dir) {
  const std::vector<std::pair<std::string, std::string>> shapes = {
      {"a.stl", "box --size-x 0.04 --size-y 0.03 --size-z 0.05"},
      {"b.stl", "box --size-x 0.02 --size-y 0.06 --size-z 0.03"},
      {"c.stl", "cylinder --radius 0.02 --height 0.08"},
      {"d.stl", "cylinder --radius 0.03 --height 0.05"},
      {"e.stl", "sphere --radius 0.025"},
      {"f.stl", "torus --radius 0.03 --minor 0.012"},
  };
  for (const auto& [file, shape] : shapes) {
    const auto space = shape.find(' ');
    const auto r = run_cli("mesh generate " + shape.substr(0, space) + " " + quote(dir / file) +
                           shape.substr(space));
    EXPECT_EQ(r.exit_code, 0) << shape << ": " << r.err;
  }
  std::filesystem::copy_file(kSrc / "data/objects/bracket.stl", dir / "bracket.stl");
  const auto m = dir / "parts.txt";
  std::ofstream(m) << "# shipped and generated parts\n"
                      "bracket.stl mm\n"
                      "bracket.stl cm bracket_cm\n"
                      "a.stl\n\n"
                      "b.stl m box_b   # a comment after the columns\n"
                      "c.stl\n"
                      "missing.stl\n"
                      "d.stl auto\n"
                      "\"e.stl\" m sphere\n"
                      "f.stl\n";
  return m;
}

/// `grasps list --json` of a database object by object, without what differs between
/// databases that hold the same grasps (grasp and run ids).
inline std::map<std::string, nlohmann::json> grasps_by_object(const std::filesystem::path& db) {
  const auto r = run_cli("grasps list --json --db " + quote(db));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::map<std::string, nlohmann::json> out;
  const nlohmann::json list = nlohmann::json::parse(r.out);
  for (auto g : list["grasps"]) {
    g.erase("id");
    g.erase("run");
    out[g["object"].get<std::string>()].push_back(g);
  }
  return out;
}

inline std::string build(const std::filesystem::path& manifest, const std::filesystem::path& db, const std::string& more = "") {
  return "db build --manifest " + quote(manifest) + kBuildArgs + " --db " + quote(db) + more;
}

/// Runs `commands` at once, one thread each.
inline std::vector<CommandResult> run_parallel(const std::vector<std::string>& commands) {
  std::vector<CommandResult> results(commands.size());
  std::vector<std::thread> workers;
  for (std::size_t i = 0; i < commands.size(); ++i) {
    workers.emplace_back([&, i] { results[i] = run_shell(commands[i]); });
  }
  for (auto& w : workers) w.join();
  return results;
}

inline std::string cli(const std::string& args) { return std::string("'") + PICKPLAN_CLI + "' " + args; }

/// Builds a manifest of 6 objects into `whole`, then into `cut` (a file or a URL) killing the
/// build with SIGKILL once some but not all grasps are stored, and builds again: the result
/// reports resumed work and equals the uninterrupted build.
inline void expect_a_killed_build_resumes(const std::filesystem::path& dir, const std::string& cut) {
  // Enough work that a kill lands inside an object: the bracket at several scales with many
  // grasps each.
  std::filesystem::copy_file(kSrc / "data/objects/bracket.stl", dir / "bracket.stl");
  const auto manifest = dir / "m.txt";
  {
    std::ofstream m(manifest);
    for (int i = 0; i < 6; ++i) m << "bracket.stl mm b" << i << "\n";
  }
  const std::string args = " --hand franka_hand --planner antipodal --n 150 --seed 2";
  const auto whole = dir / "whole.db";
  ASSERT_EQ(run_cli("db build --manifest " + quote(manifest) + args + " --db " + quote(whole))
                .exit_code,
            0);
  const auto expected = grasps_by_object(whole);
  long total = 0;
  for (const auto& [k, v] : expected) total += static_cast<long>(v.size());
  // Start the build, kill -9 it once some grasps are stored but not all.
  const auto started = run_shell(
      cli("db build --manifest " + quote(manifest) + args + " --db " + quote(cut)) +
      " >/dev/null 2>&1 & echo $!");
  ASSERT_EQ(started.exit_code, 0);
  const long pid = std::stol(started.out);
  ASSERT_GT(pid, 0);
  bool killed = false;
  for (int tries = 0; tries < 4000 && !killed; ++tries) {
    const auto r = run_cli("grasps list --json --db " + quote(cut));
    if (r.exit_code == 0) {
      const auto n = static_cast<long>(nlohmann::json::parse(r.out)["grasps"].size());
      if (n > 0 && n < total) {
        ::kill(static_cast<pid_t>(pid), SIGKILL);
        killed = true;
      }
    }
  }
  ASSERT_TRUE(killed) << "the build ended before it could be killed";
  for (int i = 0; i < 200 && ::kill(static_cast<pid_t>(pid), 0) == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto r = run_cli("db build --manifest " + quote(manifest) + args + " --db " + quote(cut) +
                         " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GE(j["counts"].value("resumed", 0) + j["counts"].value("present", 0), 1) << j.dump(1);
  EXPECT_EQ(grasps_by_object(cut), expected);
}

}  // namespace pickplan::testing
