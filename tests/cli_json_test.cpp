// The CLI's JSON is consistent across commands: contact links are names, values not computed
// are null, quaternions have w >= 0, `grasp eval` echoes its pose, usage errors are JSON too.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kBracket = quote(kSrc / "data/objects/bracket.stl");
const std::vector<std::string> kFrankaLinks = {"hand", "left_finger", "right_finger"};

json run_json(const std::string& args, int expected_exit = 0) {
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, expected_exit) << args << "\n" << r.err;
  try {
    return json::parse(r.out);
  } catch (const json::exception& e) {
    ADD_FAILURE() << args << ": stdout is not JSON (" << e.what() << "):\n" << r.out;
    return json();
  }
}

// Every object below `j` (itself included), with its JSON pointer.
void each_object(const json& j, const std::string& at,
                 const std::function<void(const json&, const std::string&)>& f) {
  if (j.is_object()) {
    f(j, at);
    for (const auto& [k, v] : j.items()) each_object(v, at + "/" + k, f);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) each_object(j[i], at + "/" + std::to_string(i), f);
  }
}

void expect_contact_links_are_names(const json& j, const std::string& what) {
  int seen = 0;
  each_object(j, "", [&](const json& o, const std::string& at) {
    if (!o.contains("point_m") || !o.contains("link")) return;
    ++seen;
    ASSERT_TRUE(o["link"].is_string()) << what << at << ": " << o.dump();
    EXPECT_NE(std::find(kFrankaLinks.begin(), kFrankaLinks.end(), o["link"].get<std::string>()),
              kFrankaLinks.end())
        << what << at << ": " << o.dump();
  });
  EXPECT_GT(seen, 0) << what << ": no contacts found";
}

void expect_quaternions_have_nonnegative_w(const json& j, const std::string& what) {
  int seen = 0;
  each_object(j, "", [&](const json& o, const std::string& at) {
    if (o.size() != 4 || !o.contains("w") || !o.contains("x")) return;
    ++seen;
    EXPECT_GE(o["w"].get<double>(), 0.0) << what << at << ": " << o.dump();
  });
  EXPECT_GT(seen, 0) << what << ": no quaternions found";
}

struct Planned {
  ScopedTempDir dir;
  std::string db;
  json plan;
  Planned() : db(quote(dir.path / "g.db")) {
    plan = run_json("grasps plan " + kBracket +
                    " --hand franka_hand --planner antipodal --n 3 --seed 1 --json --db " + db);
  }
};

TEST(CliJson, ContactLinksAreNamesInPlanShowAndExport) {
  Planned p;
  expect_contact_links_are_names(p.plan, "grasps plan");
  const auto show = run_json("grasps show 1 --json --db " + p.db);
  expect_contact_links_are_names(show, "grasps show");
  expect_contact_links_are_names(run_json("grasps export --db " + p.db), "grasps export");
  // The same grasp has the same links in the plan's output and in the database.
  bool matched = false;
  for (const auto& g : p.plan["grasps"]) {
    if (g["candidate_index"] != show["candidate_index"]) continue;
    matched = true;
    ASSERT_EQ(g["contacts"].size(), show["contacts"].size());
    for (std::size_t i = 0; i < g["contacts"].size(); ++i)
      EXPECT_EQ(g["contacts"][i]["link"], show["contacts"][i]["link"]) << i;
  }
  EXPECT_TRUE(matched);
}

TEST(CliJson, ValuesNotComputedAreNull) {
  Planned p;
  // Planners do not compute the wrench-space volume: null, not 0.
  const auto list = run_json("grasps list --json --db " + p.db);
  ASSERT_FALSE(list["grasps"].empty());
  for (const auto& g : list["grasps"]) EXPECT_TRUE(g["volume"].is_null()) << g.dump();
  const auto show = run_json("grasps show 1 --json --db " + p.db);
  EXPECT_TRUE(show["volume"].is_null());
  EXPECT_TRUE(show["quality"]["volume"].is_null());
  const auto ex = run_json("grasps export --db " + p.db);
  EXPECT_TRUE(ex["grasps"][0]["pickplan"]["volume"].is_null());
  // grasp eval computes it for a force-closure grasp, and not for a hand that touches nothing.
  const auto fc = run_json("grasp eval " + kBracket +
                           " --hand franka_hand --pose '0.002 0.015 0 1 0 0 0' --json");
  ASSERT_TRUE(fc["force_closure"].get<bool>());
  EXPECT_GT(fc["volume"].get<double>(), 0);
  const auto miss = run_json("grasp eval " + kBracket +
                             " --hand franka_hand --pose '0.5 0.015 0 1 0 0 0' --json");
  ASSERT_FALSE(miss["force_closure"].get<bool>());
  EXPECT_TRUE(miss["volume"].is_null()) << miss["volume"];
}

TEST(CliJson, GraspEvalEchoesThePoseWithNonNegativeW) {
  // The quaternion given with w < 0 is the same rotation as its negation, written with w >= 0.
  const auto e = run_json("grasp eval " + kBracket +
                          " --hand franka_hand --pose '0.5 0.015 0 0.6 0 0 -0.8' --json");
  ASSERT_TRUE(e.contains("pose")) << e.dump();
  EXPECT_EQ(e["pose"]["position"], (json{{"x", 0.5}, {"y", 0.015}, {"z", 0.0}}));
  EXPECT_NEAR(e["pose"]["orientation"]["w"].get<double>(), 0.8, 1e-12);
  EXPECT_NEAR(e["pose"]["orientation"]["x"].get<double>(), -0.6, 1e-12);
}

TEST(CliJson, QuaternionsHaveNonNegativeWEverywhere) {
  Planned p;
  expect_quaternions_have_nonnegative_w(p.plan, "grasps plan");
  // Ten grasps: among them a rotation whose plain conversion to a quaternion has w < 0.
  expect_quaternions_have_nonnegative_w(
      run_json("grasps plan " + kBracket +
               " --hand franka_hand --planner antipodal --n 10 --seed 1 --json"),
      "grasps plan --n 10");
  expect_quaternions_have_nonnegative_w(run_json("grasps show 1 --json --db " + p.db),
                                        "grasps show");
  expect_quaternions_have_nonnegative_w(run_json("grasps export --db " + p.db), "grasps export");
  expect_quaternions_have_nonnegative_w(run_json("hand info barrett_bh8 --json"), "hand info");
  const auto prim = run_json("grasps plan " + kBracket +
                             " --hand franka_hand --planner primitives --n 2 --seed 1 --json");
  expect_quaternions_have_nonnegative_w(prim, "grasps plan --planner primitives");
}

TEST(CliJson, UsageErrorsAreJsonOnStdoutUnderJson) {
  for (const auto& [args, part] : std::vector<std::pair<std::string, std::string>>{
           {"grasps lst --json", "'lst' is not a command"},
           {"grasps list --planer x --json", "unknown option '--planer'"},
           {"grasp eval --json", "required"},
           {"grasps list --run -5 --json", "--run"}}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    json j;
    ASSERT_NO_THROW(j = json::parse(r.out)) << args << ": " << r.out;
    ASSERT_TRUE(j.is_object() && j.size() == 1 && j["error"].is_string()) << args << ": " << r.out;
    EXPECT_NE(j["error"].get<std::string>().find(part), std::string::npos) << args << ": " << j;
    EXPECT_NE(r.err.find(part), std::string::npos) << args << ": the message stays on stderr";
  }
  // Without --json, stdout stays empty.
  const auto r = run_cli("grasps lst");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
}

}  // namespace
}  // namespace pickplan::testing
