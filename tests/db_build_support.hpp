#pragma once
// What the `db build` tests share: a manifest of shipped and generated parts, the grasps of a
// database object by object, commands run at once.
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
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

}  // namespace pickplan::testing
