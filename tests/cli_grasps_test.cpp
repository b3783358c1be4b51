// `pickplan grasps list/show/export` end to end on databases written through the db library.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <stdlib.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pickplan/core/rng.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "grasp_records.hpp"
#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using db::Vec3;
using nlohmann::json;

db::HandRecord hand_record(const std::string& name) {
  db::HandRecord h;
  h.name = name;
  h.file_hash = db::sha256_hex(name);
  h.file_path = name + ".yaml";
  h.joint_names = {name + "_finger_joint1", name + "_finger_joint2"};
  return h;
}

struct Populated {
  std::string bracket_hash;
  std::int64_t first_id = -1;
  int total = 0;
};

// 2 objects × 2 hands × 2 planners × 6 grasps (4 force closure each).
Populated populate(const fs::path& p) {
  auto d = db::GraspDatabase::open(p, db::OpenMode::kCreate);
  const auto bracket =
      db::make_object_record(geometry::make_demo_bracket(), "bracket", "bracket.stl", "mm");
  const std::int64_t objects[2] = {
      d.upsert_object(bracket),
      d.upsert_object(db::make_object_record(geometry::make_cylinder(0.03, 0.1), "can", "", "m"))};
  const std::int64_t hands[2] = {d.upsert_hand(hand_record("franka_hand")),
                                 d.upsert_hand(hand_record("robotiq_2f85"))};
  Rng rng(17);
  Populated out;
  out.bracket_hash = bracket.hash;
  for (const auto o : objects) {
    for (const auto h : hands) {
      for (const char* planner : {"surface-normal", "medial-grid"}) {
        const auto run = d.begin_run({o, h, planner, R"({"n":6})", 5}).run.id;
        for (int i = 0; i < 6; ++i) {
          const auto id = d.add_grasp(run, random_jaw_grasp(rng, i));
          if (out.first_id < 0) out.first_id = id;
          ++out.total;
        }
        d.finish_run(run, db::RunSummary{.time_s = 0.01,
                                         .candidates = 10,
                                         .evaluated = 6,
                                         .force_closure = 4,
                                         .distinct_fc = 4});
      }
    }
  }
  return out;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CliGrasps, ListFiltersAndOrder) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  const auto pop = populate(db);
  auto r = run_cli("grasps list --db " + quote(db) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_EQ(j["count"], pop.total);
  ASSERT_EQ(j["grasps"].size(), static_cast<std::size_t>(pop.total));
  for (std::size_t i = 1; i < j["grasps"].size(); ++i) {
    const auto& a = j["grasps"][i - 1];
    const auto& b = j["grasps"][i];
    ASSERT_GE(a["force_closure"].get<bool>(), b["force_closure"].get<bool>());
    if (a["force_closure"] == b["force_closure"]) {
      ASSERT_GE(a["epsilon"].get<double>(), b["epsilon"].get<double>());
    }
  }
  r = run_cli("grasps list --db " + quote(db) +
              " --object bracket --hand robotiq_2f85 --planner medial-grid --fc --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["count"], 4);
  for (const auto& g : j["grasps"]) {
    EXPECT_EQ(g["object"], "bracket");
    EXPECT_EQ(g["hand"], "robotiq_2f85");
    EXPECT_EQ(g["planner"], "medial-grid");
    EXPECT_TRUE(g["force_closure"].get<bool>());
  }
  // By hash prefix, with a limit; the people's table.
  r = run_cli("grasps list --db " + quote(db) + " --object " + pop.bracket_hash.substr(0, 10) +
              " --limit 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bracket"), std::string::npos);
  EXPECT_NE(r.out.find("3 grasps"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("can "), std::string::npos) << r.out;
  // Nothing matches: exit 1 (no result).
  r = run_cli("grasps list --db " + quote(db) + " --object mug --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(json::parse(r.out)["count"], 0);
}

TEST(CliGrasps, ShowEveryField) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  const auto pop = populate(db);
  const auto lib = db::GraspDatabase::open(db, db::OpenMode::kReadOnly).get_grasp(pop.first_id);
  ASSERT_TRUE(lib.has_value());
  auto r =
      run_cli("grasps show " + std::to_string(pop.first_id) + " --db " + quote(db) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  const auto& g = lib->grasp;
  EXPECT_EQ(j["id"], pop.first_id);
  EXPECT_EQ(j["object"], "bracket");
  EXPECT_EQ(j["hand"], "franka_hand");
  EXPECT_EQ(j["planner"], "surface-normal");
  EXPECT_EQ(j["planner_settings"]["n"], 6);
  EXPECT_EQ(j["seed"], 5);
  EXPECT_EQ(j["final_q"].get<std::vector<double>>(), g.final_q);  // exact through JSON
  EXPECT_EQ(j["pose"]["position"]["x"].get<double>(), g.pose.translation().x());
  EXPECT_EQ(j["contacts"].size(), 2u);
  EXPECT_EQ(j["contacts"][1]["model"], "soft_finger");
  EXPECT_EQ(j["quality"]["epsilon"].get<double>(), g.quality.epsilon);
  EXPECT_TRUE(j["quality"]["robust_epsilon"].is_null()) << "NaN: not computed";
  EXPECT_EQ(j["run_info"]["status"], "ok");
  EXPECT_EQ(j["run_info"]["grasps"], 6);
  EXPECT_EQ(j["joint_names"][0], "franka_hand_finger_joint1");
  // People's text.
  r = run_cli("grasps show " + std::to_string(pop.first_id) + " --db " + quote(db));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("surface-normal"), std::string::npos) << r.out;
  // Unknown id → 2; not a number → 2.
  r = run_cli("grasps show 999999 --db " + quote(db));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no such id"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("grasps show seven --db " + quote(db)).exit_code, 2);
}

TEST(CliGrasps, ExportMoveitShaped) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  populate(db);
  const auto out = d.path / "bracket.json";
  auto r = run_cli("grasps export --db " + quote(db) + " --format json --object bracket --hand " +
                   "franka_hand --out " + quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("exported 12 grasps"), std::string::npos) << r.out;
  const auto j = json::parse(slurp(out));
  EXPECT_EQ(j["count"], 12);
  const auto lib = db::GraspDatabase::open(db, db::OpenMode::kReadOnly);
  for (const auto& m : j["grasps"]) {
    const auto id = m["pickplan"]["db_id"].get<std::int64_t>();
    EXPECT_EQ(m["id"], "pickplan-" + std::to_string(id));
    const auto s = lib.get_grasp(id);
    ASSERT_TRUE(s.has_value());
    const auto& g = s->grasp;
    EXPECT_EQ(m["grasp_pose"]["header"]["frame_id"], "bracket");
    // pickplan.tcp_pose is the stored TCP pose; grasp_pose the mount's parent link
    // (CliGraspsExport tests that frame).
    const auto& pos = m["pickplan"]["tcp_pose"]["position"];
    EXPECT_EQ(pos["x"].get<double>(), g.pose.translation().x());
    EXPECT_EQ(pos["z"].get<double>(), g.pose.translation().z());
    const auto& o = m["pickplan"]["tcp_pose"]["orientation"];
    const Eigen::Quaterniond q(o["w"].get<double>(), o["x"].get<double>(), o["y"].get<double>(),
                               o["z"].get<double>());
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_LT((q.toRotationMatrix() - g.pose.linear()).norm(), 1e-12);
    EXPECT_EQ(m["pre_grasp_posture"]["joint_names"][1], "franka_hand_finger_joint2");
    EXPECT_EQ(m["pre_grasp_posture"]["points"][0]["positions"].get<std::vector<double>>(),
              g.preshape_q);
    EXPECT_EQ(m["grasp_posture"]["points"][0]["positions"].get<std::vector<double>>(), g.final_q);
    const auto& app = m["pre_grasp_approach"];
    EXPECT_EQ(app["direction"]["header"]["frame_id"], "bracket");
    EXPECT_NEAR(app["direction"]["vector"]["x"].get<double>(), g.approach.x(), 1e-12);
    EXPECT_DOUBLE_EQ(app["desired_distance"].get<double>(), 0.10);
    EXPECT_DOUBLE_EQ(app["min_distance"].get<double>(), 0.05);
    EXPECT_NEAR(m["post_grasp_retreat"]["direction"]["vector"]["y"].get<double>(), -g.approach.y(),
                1e-12);
    EXPECT_EQ(m["grasp_quality"].get<double>(), g.quality.epsilon);
    EXPECT_TRUE(m.contains("max_contact_force"));
    const auto& x = m["pickplan"];
    EXPECT_EQ(x["contacts"].size(), g.contacts.size());
    EXPECT_EQ(x["force_closure"], g.quality.force_closure);
    EXPECT_TRUE(std::isnan(g.quality.volume) ? x["volume"].is_null()
                                              : x["volume"].get<double>() == g.quality.volume);
    EXPECT_EQ(x["planner"], g.planner);
    EXPECT_EQ(x["seed"], 5);
  }
  // To stdout, with distances; a bad format or distance is a usage error.
  r = run_cli("grasps export --db " + quote(db) +
              " --object can --fc --limit 2 --approach-distance 0.2 --min-distance 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = json::parse(r.out);
  EXPECT_EQ(s["count"], 2);
  EXPECT_DOUBLE_EQ(s["grasps"][0]["post_grasp_retreat"]["desired_distance"].get<double>(), 0.2);
  EXPECT_EQ(run_cli("grasps export --db " + quote(db) + " --format xml").exit_code, 2);
  EXPECT_EQ(run_cli("grasps export --db " + quote(db) + " --min-distance 0.5").exit_code, 2);
  EXPECT_EQ(run_cli("grasps export --db " + quote(db) + " --object nothing").exit_code, 1);
}

TEST(CliGrasps, DefaultPathEnvAndBadFiles) {
  ScopedTempDir d;
  const auto db = d.path / "env.db";
  const auto pop = populate(db);
  // $PICKPLAN_DB when --db is absent.
  ASSERT_EQ(setenv("PICKPLAN_DB", db.c_str(), 1), 0);
  auto r = run_cli("grasps list --json");
  unsetenv("PICKPLAN_DB");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["count"], pop.total);
  // Else pickplan.db in the working directory; missing → 2 and not created.
  const auto cwd = fs::current_path();
  fs::current_path(d.path);
  r = run_cli("grasps list");
  const bool created = fs::exists(d.path / "pickplan.db");
  fs::copy_file(db, d.path / "pickplan.db");
  const auto r2 = run_cli("grasps show " + std::to_string(pop.first_id) + " --json");
  fs::current_path(cwd);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("pickplan.db"), std::string::npos) << r.err;
  EXPECT_FALSE(created);
  EXPECT_EQ(r2.exit_code, 0) << r2.err;
  // Missing file for show and export too.
  EXPECT_EQ(run_cli("grasps show 1 --db " + quote(d.path / "none.db")).exit_code, 2);
  EXPECT_EQ(run_cli("grasps export --db " + quote(d.path / "none.db")).exit_code, 2);
  EXPECT_FALSE(fs::exists(d.path / "none.db"));
  // Random bytes, a truncated copy, another application's SQLite file: 2, file untouched.
  const auto junk = d.path / "junk.db";
  std::ofstream(junk, std::ios::binary) << std::string(5000, '\x7f') << "garbage";
  const auto trunc = d.path / "trunc.db";
  const std::string full = slurp(db);
  std::ofstream(trunc, std::ios::binary) << full.substr(0, full.size() / 2 + 7);
  const auto foreign = d.path / "foreign.db";
  {
    sqlite3* f = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &f), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(f, "CREATE TABLE invoices(id INTEGER PRIMARY KEY, total REAL)", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(f);
  }
  for (const auto& [file, msg] : std::vector<std::pair<fs::path, std::string>>{
           {junk, "not a grasp database"},
           {trunc, "truncated"},
           {foreign, "another application's SQLite database"}}) {
    const std::string before = slurp(file);
    const auto mtime = fs::last_write_time(file);
    for (const std::string cmd :
         {"grasps list --json --db ", "grasps show 1 --db ", "grasps export --format json --db "}) {
      r = run_cli(cmd + quote(file));
      EXPECT_EQ(r.exit_code, 2) << cmd << file;
      EXPECT_NE(r.err.find(msg), std::string::npos) << r.err;
    }
    EXPECT_EQ(slurp(file), before) << file;
    EXPECT_EQ(fs::last_write_time(file), mtime) << file;
  }
}

TEST(CliGrasps, RealObjectHashIsStable) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto obj = shared_data() / "objects/ycb/YcbTomatoSoupCan/textured_simple_reoriented.obj";
  ASSERT_TRUE(fs::exists(obj)) << obj;
  geometry::MeshLoadSettings ls;
  ls.unit = geometry::LengthUnit::kMetre;
  const auto a = db::make_object_record(geometry::load_mesh(obj, ls).mesh, "soup", obj, "m");
  const auto b = db::make_object_record(geometry::load_mesh(obj, ls), obj);
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(b.name, "textured_simple_reoriented");
  EXPECT_EQ(b.unit, "m");
  EXPECT_EQ(b.source_path, obj.string());
  ScopedTempDir d;
  const auto p = d.path / "soup.db";
  {
    auto dbh = db::GraspDatabase::open(p, db::OpenMode::kCreate);
    const auto o1 = dbh.upsert_object(a);
    EXPECT_EQ(dbh.upsert_object(b), o1) << "same triangles: the same object";
    const auto run =
        dbh.begin_run({o1, dbh.upsert_hand(hand_record("franka_hand")), "antipodal", "{}", 1})
            .run.id;
    Rng rng(1);
    dbh.add_grasp(run, random_jaw_grasp(rng, 1));
    EXPECT_GT(dbh.object(o1)->triangles, 1000);
  }
  const auto r = run_cli("grasps list --db " + quote(p) + " --object " + a.hash + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["count"], 1);
  EXPECT_EQ(j["grasps"][0]["object"], "soup");
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

// Exporting onto the database itself (or a link to it) is refused; the database is untouched.
TEST(CliGrasps, ExportRefusesToWriteOverTheDatabase) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  populate(db);
  const auto before = slurp(db);
  auto r = run_cli("grasps export --db " + quote(db) + " --format json --out " + quote(db));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.err.find("is the database being exported"), std::string::npos) << r.err;
  fs::create_symlink(db, d.path / "link.json");
  r = run_cli("grasps export --db " + quote(db) + " --format json --out " +
              quote(d.path / "link.json"));
  EXPECT_EQ(r.exit_code, 2);
  // A hard link, another spelling of the path, the database named by $PICKPLAN_DB, and
  // SQLite's -wal/-shm files beside it (present or not).
  fs::create_hard_link(db, d.path / "hard.json");
  fs::create_directories(d.path / "sub");
  for (const auto& out : {d.path / "hard.json", d.path / "sub" / ".." / "g.db",
                          fs::path(db.string() + "-wal"), fs::path(db.string() + "-shm")}) {
    r = run_cli("grasps export --db " + quote(db) + " --format json --out " + quote(out));
    EXPECT_EQ(r.exit_code, 2) << out;
    EXPECT_NE(r.err.find("nothing was written"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(db.string() + "-wal")) << out;
  }
  ASSERT_EQ(setenv("PICKPLAN_DB", db.c_str(), 1), 0);
  r = run_cli("grasps export --format json --out " + quote(d.path / "hard.json"));
  unsetenv("PICKPLAN_DB");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(slurp(db), before);
  EXPECT_EQ(run_cli("grasps list --db " + quote(db)).exit_code, 0);
  // An --out that is another file is replaced as a whole; no temporary file is left.
  std::ofstream(d.path / "old.json") << "old";
  r = run_cli("grasps export --db " + quote(db) + " --format json --out " +
              quote(d.path / "old.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(slurp(d.path / "old.json"))["format"], "pickplan-moveit-grasps");
  int files = 0;
  for (const auto& e : fs::directory_iterator(d.path)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 4) << "g.db, link.json, hard.json, old.json";
}

}  // namespace
}  // namespace pickplan::testing
