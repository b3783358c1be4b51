// `cmake --install` gives a `pickplan` that runs from its prefix and finds its shipped data
// there; the README's first command builds only the program.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CliInstall, InstalledPickplanRunsFromItsPrefixWithItsData) {
  ScopedTempDir d;
  const fs::path prefix = d.path / "prefix";
  const std::string install = "cmake --install " + quote(PICKPLAN_BUILD_DIR) + " --prefix " +
                              quote(prefix) + " >" + quote(d.path / "install.log") + " 2>&1";
  ASSERT_EQ(std::system(install.c_str()), 0) << slurp(d.path / "install.log");
  const fs::path exe = prefix / "bin" / "pickplan";
  ASSERT_TRUE(fs::is_regular_file(exe)) << slurp(d.path / "install.log");
  // Run it from elsewhere, without PICKPLAN_DATA: the hands come from prefix/share/pickplan.
  const std::string out = (d.path / "hands.json").string();
  const std::string cmd =
      "cd / && env -u PICKPLAN_DATA " + quote(exe) + " hand list --json >" + quote(out) + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(out);
  const auto hands = json::parse(slurp(out))["hands"];
  ASSERT_GE(hands.size(), 6u) << hands;
  const std::string share = (prefix / "share" / "pickplan" / "hands").string();
  for (const auto& h : hands) {
    const std::string file = h.contains("file") ? h["file"].get<std::string>() : h.dump();
    EXPECT_EQ(file.rfind(share, 0), 0u) << file;
  }
  for (const char* f :
       {"robots/panda/panda.urdf", "scenarios/fdm_unloading.yaml", "objects/bracket.stl"})
    EXPECT_TRUE(fs::is_regular_file(prefix / "share" / "pickplan" / f)) << f;
}

TEST(CliInstall, ReadmeQuickstartBuildsOnlyTheProgram) {
  const fs::path src = PICKPLAN_SOURCE_DIR;
  const std::string readme = slurp(src / "README.md");
  const auto block = readme.find("```sh\n");
  ASSERT_NE(block, std::string::npos);
  const std::string first = readme.substr(block + 6, readme.find("\n", block + 6) - block - 6);
  EXPECT_NE(first.find("cmake --workflow --preset app "), std::string::npos) << first;
  const auto presets = json::parse(slurp(src / "CMakePresets.json"));
  bool found = false;
  for (const auto& b : presets["buildPresets"]) {
    if (b["name"] != "app") continue;
    found = true;
    EXPECT_EQ(b["targets"], json::array({"pickplan"}));
  }
  EXPECT_TRUE(found) << "no build preset 'app'";
  // The second command is the one CI runs.
  const std::string ci = slurp(src / ".ci/run");
  const auto second = readme.find("```sh\n", block + 6);
  ASSERT_NE(second, std::string::npos);
  const std::string test_cmd =
      readme.substr(second + 6, readme.find("\n", second + 6) - second - 6);
  EXPECT_NE(ci.find(test_cmd), std::string::npos) << test_cmd;
}

}  // namespace
}  // namespace pickplan::testing
