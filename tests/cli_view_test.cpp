// `pickplan view` end to end: bad input exits 2 saying what and how to fix it, the server binds
// loopback only unless --host says otherwise, a port in use moves it to another (said on
// stderr), the export is a page that needs no server, a missing page build says how to get it.
#include <arpa/inet.h>
#include <gtest/gtest.h>

#include <cstring>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pickplan/viewer/glb.hpp"
#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;

const fs::path kBracket = kSrc / "data/objects/bracket.stl";

// The page is built when node and the viewer's packages were there at configure time; without
// it the tests that serve or export skip, and fail under CI=true.
#define REQUIRE_VIEWER_PAGE()                                                            \
  do {                                                                                   \
    if (!fs::exists(fs::path(PICKPLAN_BUILD_DIR) / "viewer/bundle.js")) {                \
      const char* ci = std::getenv("CI");                                                \
      if (ci != nullptr && std::string(ci) == "true")                                    \
        FAIL() << "CI=true but the viewer page "                                         \
                  "is not built";                                                        \
      GTEST_SKIP() << "the viewer page is not built (needs node and npm ci in viewer/)"; \
    }                                                                                    \
  } while (0)

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(ViewCli, BadInputExitsTwoSayingWhatAndHow) {
  ScopedTempDir d;
  std::ofstream(d.path / "bad.json") << "{not json";
  std::ofstream(d.path / "traj.json")
      << R"({"joint_names": ["elbow"], "points": [{"positions": [0], "velocities": [0], "accelerations": [0], "time_from_start": 0}]})";
  const std::string panda = quote(kSrc / "data/robots/panda/panda.urdf");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"view", "nothing to show"},
      {"view --q '0 0'", "give it with --robot URDF"},
      {"view --grasps " + quote(d.path / "missing.json"), "missing.json"},
      {"view --grasps " + quote(d.path / "bad.json"), "not JSON"},
      {"view --robot " + panda + " --q '0 1'", "2 joint values for 'panda', which has 8"},
      {"view --robot " + panda + " --q '0 x'", "'x' is not a finite number"},
      {"view --robot " + panda + " --trajectory " + quote(d.path / "traj.json"),
       "joint 'elbow' is not a moving joint of robot 'panda'"},
      {"view " + quote(kBracket) + " --port 70000", "--port 70000: give 0 ... 65535"},
      {"view " + quote(kBracket) + " --host example.com", "not an IPv4 address"},
      {"view --db " + quote(d.path / "none.db"), "none.db"},
      {"view --object bracket", "give the database (--db F)"},
      {"view " + quote(kBracket) + " --grasps " + quote(d.path / "bad.json") + " --db x.db",
       "drop one"},
  };
  for (const auto& [args, says] : cases) {
    const auto r = run_cli(args + " --serve-for 0.1");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err << r.out;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
  }
}

TEST(ViewCli, WithoutThePageSaysHowToGetIt) {
  ScopedTempDir d;
  const auto r = run_cli("view " + quote(kBracket) + " --serve-for 0.1",
                         "PICKPLAN_VIEWER_DIR=" + quote(d.path));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("scripts/install-deps"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("npm ci"), std::string::npos) << r.err;
}

TEST(ViewCli, PortInUseTakesAnotherAndSaysWhich) {
  REQUIRE_VIEWER_PAGE();
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  ::inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t len = sizeof sa;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
  const int taken = ntohs(sa.sin_port);
  const auto r =
      run_cli("view " + quote(kBracket) + " --port " + std::to_string(taken) + " --serve-for 0.2");
  ::close(fd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto at = r.err.find("port ");
  int was = -1, moved = -1;
  ASSERT_NE(at, std::string::npos) << r.err;
  ASSERT_EQ(std::sscanf(r.err.c_str() + at, "port %d is in use; serving on port %d", &was, &moved), 2)
      << r.err;
  EXPECT_EQ(was, taken);
  EXPECT_NE(moved, taken);
  EXPECT_NE(r.out.find("http://127.0.0.1:" + std::to_string(moved) + "/"), std::string::npos)
      << r.out;
}

// The address the server listening on `port` is bound to, as /proc/net/tcp has it (hex).
std::string listening_address(int port) {
  std::ifstream f("/proc/net/tcp");
  std::string line;
  char want[8];
  std::snprintf(want, sizeof want, ":%04X", port);
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::string slot, local, remote, state;
    in >> slot >> local >> remote >> state;
    if (state == "0A" && local.size() > 5 && local.substr(local.size() - 5) == want)
      return local.substr(0, local.size() - 5);
  }
  return "(not listening)";
}

// Starts `pickplan view ARGS --port 0`, reads the URL it prints, returns the bound address.
std::string bound_address(const std::string& args) {
  const std::string cmd =
      "'" + std::string(PICKPLAN_CLI) + "' view " + args + " --port 0 --serve-for 1 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  char line[256] = {};
  std::string address = "(no URL)";
  int port = -1;
  if (std::fgets(line, sizeof line, p) != nullptr) {
    const char* colon = std::strrchr(line, ':');  // http://HOST:PORT/
    if (colon != nullptr && std::sscanf(colon, ":%d/", &port) == 1) address = listening_address(port);
  }
  ::pclose(p);
  return address;
}

TEST(ViewCli, ServesOnLoopbackUnlessHostIsGiven) {
  REQUIRE_VIEWER_PAGE();
  EXPECT_EQ(bound_address(quote(kBracket)), "0100007F");  // 127.0.0.1
  EXPECT_EQ(bound_address(quote(kBracket) + " --host 0.0.0.0"), "00000000");
}

TEST(ViewCli, ExportIsAPageThatNeedsNoServer) {
  REQUIRE_VIEWER_PAGE();
  ScopedTempDir d;
  const auto plan = run_cli("grasps plan " + quote(kBracket) +
                            " --hand franka_hand --planner antipodal --n 10 --seed 2 --json");
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  std::ofstream(d.path / "g.json") << plan.out;
  const auto r =
      run_cli("view --grasps " + quote(d.path / "g.json") + " --export " + quote(d.path / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = slurp(d.path / "out/index.html"), glb = slurp(d.path / "out/scene.glb");
  EXPECT_EQ(html.find("src=\"bundle.js\""), std::string::npos);
  EXPECT_EQ(html.find("fetch('http"), std::string::npos);
  EXPECT_NE(html.find("<script id=\"pickplan-glb\" type=\"application/octet-stream\">" +
                      viewer::base64(glb) + "</script>"),
            std::string::npos);
  const auto parsed = viewer::parse_glb(glb);
  const auto& meta = parsed.gltf["scenes"][0]["extras"]["pickplan"];
  const auto planned = nlohmann::json::parse(plan.out);
  ASSERT_EQ(meta["grasps"].size(), planned["grasps"].size());
  for (std::size_t i = 0; i < meta["grasps"].size(); ++i)
    EXPECT_EQ(meta["grasps"][i]["epsilon"], planned["grasps"][i]["epsilon"]) << i;
  EXPECT_EQ(meta["hand"]["name"], "franka_hand");
}

TEST(ViewCli, ServesUntilSigterm) {
  REQUIRE_VIEWER_PAGE();
  const auto r = run_shell("{ '" + std::string(PICKPLAN_CLI) + "' view " + quote(kBracket) +
                           " --port 0 & p=$!; sleep 0.5; kill -TERM $p; wait $p; echo rc=$?; }");
  EXPECT_NE(r.out.find("http://127.0.0.1:"), std::string::npos) << r.out << r.err;
  EXPECT_NE(r.out.find("rc=0"), std::string::npos) << r.out << r.err;
}

nlohmann::json glb_meta(const fs::path& glb) {
  return viewer::parse_glb(slurp(glb)).gltf["scenes"][0]["extras"]["pickplan"];
}

TEST(ViewCli, ShowsTheGraspsOfADatabase) {
  REQUIRE_VIEWER_PAGE();
  ScopedTempDir d;
  const std::string db = quote(d.path / "g.db");
  ASSERT_EQ(run_cli("grasps plan " + quote(kBracket) +
                    " --hand franka_hand --planner antipodal "
                    "--n 8 --seed 4 --db " +
                    db)
                .exit_code,
            0);
  const auto listed = run_cli("grasps list --db " + db + " --json");
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const auto r = run_cli("view --db " + db + " --export " + quote(d.path / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto meta = glb_meta(d.path / "out/scene.glb");
  const auto grasps = nlohmann::json::parse(listed.out)["grasps"];
  ASSERT_EQ(meta["grasps"].size(), grasps.size());
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_EQ(meta["grasps"][i]["index"], grasps[i]["id"]);
    EXPECT_EQ(meta["grasps"][i]["epsilon"], grasps[i]["epsilon"]);
  }
  EXPECT_EQ(meta["object"]["name"], "bracket");
  // Another object's name finds nothing, and says how to look.
  // One grasp as `grasps show --json` prints it: drawn on the mesh given.
  const auto shown = run_cli("grasps show " + std::to_string(grasps[0]["id"].get<long>()) +
                             " --db " + db + " --json");
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  std::ofstream(d.path / "one.json") << shown.out;
  const auto no_mesh = run_cli("view --grasps " + quote(d.path / "one.json") + " --serve-for 0.1");
  EXPECT_EQ(no_mesh.exit_code, 2);
  EXPECT_NE(no_mesh.err.find("is not a mesh file here; give the mesh"), std::string::npos)
      << no_mesh.err;
  ASSERT_EQ(run_cli("view " + quote(kBracket) + " --grasps " + quote(d.path / "one.json") +
                    " --export " + quote(d.path / "one"))
                .exit_code,
            0);
  const auto one = glb_meta(d.path / "one/scene.glb");
  ASSERT_EQ(one["grasps"].size(), 1u);
  EXPECT_EQ(one["grasps"][0]["index"], grasps[0]["id"]);
  EXPECT_EQ(one["grasps"][0]["epsilon"], grasps[0]["epsilon"]);
  const auto none = run_cli("view --db " + db + " --object nosuch --export " + quote(d.path / "x"));
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("pickplan grasps list --db"), std::string::npos) << none.err;
}

TEST(ViewCli, PlaysAPickPlanApproachThenLift) {
  REQUIRE_VIEWER_PAGE();
  ScopedTempDir d;
  // A plan shaped as `pickplan pick --out` writes it: the approach and the lift trajectories.
  const std::string names = R"(["panda_joint1", "panda_joint2"])";
  auto traj = [&](double q0, double q1, double t) {
    return R"({"joint_names": )" + names + R"(, "points": [{"positions": [)" + std::to_string(q0) +
           R"(, 0], "velocities": [0, 0], "accelerations": [0, 0], "time_from_start": 0}, {"positions": [)" +
           std::to_string(q1) +
           R"(, 0.5], "velocities": [0, 0], "accelerations": [0, 0], "time_from_start": )" +
           std::to_string(t) + "}]}";
  };
  std::ofstream(d.path / "plan.json") << R"({"status": "success", "approach": )" << traj(0, 1, 2)
                                      << R"(, "lift": )" << traj(1, 1.2, 0.5) << "}";
  const auto r =
      run_cli("view --robot " + quote(kSrc / "data/robots/panda/panda.urdf") + " --trajectory " +
              quote(d.path / "plan.json") + " --export " + quote(d.path / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto meta = glb_meta(d.path / "out/scene.glb");
  EXPECT_DOUBLE_EQ(meta["trajectory"]["duration_s"].get<double>(), 2.5);
  EXPECT_EQ(meta["trajectory"]["points"], 3);  // the lift starts where the approach ends
  EXPECT_DOUBLE_EQ(meta["robot"]["q"][0].get<double>(), 0.0);  // standing at the start
  // `pickplan pick --json` alone holds no trajectory: the error says where to get one.
  std::ofstream(d.path / "pick.json")
      << R"({"status": "success", "trajectory": {"approach_s": 2}})";
  const auto bad = run_cli("view --robot " + quote(kSrc / "data/robots/panda/panda.urdf") +
                           " --trajectory " + quote(d.path / "pick.json") + " --serve-for 0.1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--trajectory"), std::string::npos) << bad.err;
}

TEST(ViewCli, InstalledProgramUsesItsInstalledPage) {
  REQUIRE_VIEWER_PAGE();
  ScopedTempDir d;
  const fs::path prefix = d.path / "prefix";
  const std::string install = "cmake --install " + quote(PICKPLAN_BUILD_DIR) + " --prefix " +
                              quote(prefix) + " >" + quote(d.path / "install.log") + " 2>&1";
  ASSERT_EQ(std::system(install.c_str()), 0) << slurp(d.path / "install.log");
  const fs::path page = prefix / "share/pickplan/viewer";
  EXPECT_TRUE(fs::is_regular_file(page / "index.html"));
  EXPECT_TRUE(fs::is_regular_file(page / "bundle.js"));
  const auto r = run_shell("cd / && env -u PICKPLAN_VIEWER_DIR " + quote(prefix / "bin/pickplan") +
                           " view " + quote(kBracket) + " --export " + quote(d.path / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("the page from " + page.string()), std::string::npos) << r.out;
}

}  // namespace
}  // namespace pickplan::testing
