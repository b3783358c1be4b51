// Grasp file formats of other tools. ACRONYM-style HDF5: `grasps export --format acronym`
// writes what h5py (the other side's reader) reads with ACRONYM's keys and shapes, and
// `sim grasp --grasps F.h5` reads it back to the same grasp. GraspIt! world files: written,
// parsed back, and simulated as the stored grasp.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <thread>

#include "pickplan/db/graspit.hpp"
#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// A grasp database in `dir` holding n antipodal Franka-hand grasps on the shipped bracket.
fs::path planned_bracket_db(const fs::path& dir, int n, int seed) {
  const auto db = dir / "g.db";
  EXPECT_EQ(run_cli("grasps plan " + quote(kSrc / "data/objects/bracket.stl") +
                    " --hand franka_hand --planner antipodal --n " + std::to_string(n) +
                    " --seed " + std::to_string(seed) + " --db " + quote(db))
                .exit_code,
            0);
  return db;
}

/// A `--pose` argument ("x y z qx qy qz qw", 17 digits) from a JSON pose.
std::string pose_arg(const json& p) {
  char pose[256];
  std::snprintf(pose, sizeof pose, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g",
                p["position"]["x"].get<double>(), p["position"]["y"].get<double>(),
                p["position"]["z"].get<double>(), p["orientation"]["x"].get<double>(),
                p["orientation"]["y"].get<double>(), p["orientation"]["z"].get<double>(),
                p["orientation"]["w"].get<double>());
  return pose;
}

/// Runs a Python script with Debian's interpreter (h5py, numpy); its stdout.
CommandResult python(const fs::path& dir, const std::string& script) {
  const auto file = dir / "script.py";
  std::ofstream(file) << script;
  return run_shell("/usr/bin/python3 " + quote(file));
}

TEST(CliAcronym, H5pyReadsTheKeysShapesAndValuesAndSimGraspReadsItBack) {
  ScopedTempDir d;
  const auto db = planned_bracket_db(d.path, 8, 3);
  const auto bracket = kSrc / "data/objects/bracket.stl";
  const auto h5 = d.path / "bracket.h5";
  auto r = run_cli("grasps export --db " + quote(db) + " --format acronym --out " + quote(h5) +
                   " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["count"], 8);
  const auto listed = json::parse(run_cli("grasps list --json --db " + quote(db)).out)["grasps"];
  ASSERT_EQ(listed.size(), 8u);

  // h5py: ACRONYM's keys and shapes; the TCP is the gripper frame times the hand's TCP offset
  // (franka_hand: 0.1034 m along z).
  r = python(d.path, "import h5py, json, numpy as np\n"
                     "f = h5py.File('" + h5.string() + "', 'r')\n"
                     "T = f['grasps/transforms'][()]\n"
                     "tcp = f['grasps/pickplan/tcp_transforms'][()]\n"
                     "off = np.linalg.inv(T[0]) @ tcp[0]\n"
                     "print(json.dumps({'shape': list(T.shape), 'dtype': str(T.dtype),\n"
                     "  'file': f['object/file'][()].decode(), 'scale': float(f['object/scale'][()]),\n"
                     "  'gripper': f['gripper/type'][()].decode(),\n"
                     "  'mass': float(f['object/mass'][()]), 'com': f['object/com'][()].tolist(),\n"
                     "  'eps': f['grasps/qualities/pickplan/epsilon'][()].tolist(),\n"
                     "  'fc': f['grasps/qualities/pickplan/force_closure'][()].tolist(),\n"
                     "  'ids': f['grasps/pickplan/ids'][()].tolist(),\n"
                     "  'offset': off.tolist(),\n"
                     "  'rigid': bool(np.allclose(T[:, :3, :3] @ T[:, :3, :3].transpose(0, 2, 1), np.eye(3)))}))\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["shape"], json({8, 4, 4}));
  EXPECT_EQ(j["dtype"], "float64");
  EXPECT_EQ(j["file"], bracket.string());
  EXPECT_DOUBLE_EQ(j["scale"].get<double>(), 0.001);  // the bracket is read in millimetres
  EXPECT_EQ(j["gripper"], "franka_hand");
  EXPECT_GT(j["mass"].get<double>(), 0);
  EXPECT_TRUE(j["rigid"].get<bool>());
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(j["ids"][i], listed[i]["id"]) << i;  // the export keeps the list's order
    EXPECT_DOUBLE_EQ(j["eps"][i].get<double>(), listed[i]["epsilon"].get<double>()) << i;
    EXPECT_EQ(j["fc"][i], 1);
  }
  const auto& off = j["offset"];  // the hand's TCP in its palm link frame
  EXPECT_NEAR(off[2][3].get<double>(), 0.1034, 1e-9) << off.dump();
  EXPECT_NEAR(off[0][3].get<double>(), 0, 1e-9);
  EXPECT_NEAR(off[0][0].get<double>(), 1, 1e-9);

  // Read back: simulating grasp 0 of the HDF5 file is simulating the stored grasp's pose.
  const auto shown = json::parse(
      run_cli("grasps show " + std::to_string(listed[0]["id"].get<long>()) + " --json --db " + quote(db)).out);
  const std::string pose = pose_arg(shown["pose"]);
  auto from_file = json::parse(run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --grasps " +
                                       quote(h5) + " --index 0 --json")
                                   .out)["results"][0];
  auto from_pose = json::parse(run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --pose '" +
                                       pose + "' --json")
                                   .out)["results"][0];
  // The pose printed with 17 digits and read back differs from the stored one in the last bit;
  // the contact simulation turns that into differences of 1e-5.
  const auto same_outcome = [](const json& a, const json& b) {
    for (const char* k : {"holds", "fingers_gripping", "fingers_at_end", "failed_phase", "steps"}) {
      EXPECT_EQ(a[k], b[k]) << k;
    }
    EXPECT_NEAR(a["closed_q"][0].get<double>(), b["closed_q"][0].get<double>(), 1e-9);
    EXPECT_NEAR(a["max_translation_m"].get<double>(), b["max_translation_m"].get<double>(), 1e-5);
    EXPECT_NEAR(a["max_rotation_rad"].get<double>(), b["max_rotation_rad"].get<double>(), 1e-3);
  };
  same_outcome(from_file, from_pose);
  // The same through h5py's own file, without pickplan's TCP poses (what ACRONYM ships): the
  // gripper frames moved to the hand's TCP.
  r = python(d.path, "import h5py\n"
                     "src = h5py.File('" + h5.string() + "', 'r')\n"
                     "with h5py.File('" + (d.path / "plain.h5").string() + "', 'w') as f:\n"
                     "    f['object/file'] = src['object/file'][()]\n"
                     "    f['object/scale'] = 0.001\n"
                     "    f['grasps/transforms'] = src['grasps/transforms'][()]\n"
                     "    f['grasps/qualities/flex/object_in_gripper'] = [1] * 8\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto from_plain = json::parse(run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --grasps " +
                                        quote(d.path / "plain.h5") + " --index 0 --json")
                                    .out)["results"][0];
  same_outcome(from_plain, from_pose);
  // The file holds no times: the same grasps exported again a second later are the same bytes.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  const auto again = d.path / "again.h5";
  ASSERT_EQ(run_cli("grasps export --db " + quote(db) + " --format acronym --out " + quote(again))
                .exit_code,
            0);
  const auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(again), bytes(h5));
}

TEST(CliAcronym, BadFilesAndSelectionsExitTwo) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  const auto bracket = kSrc / "data/objects/bracket.stl";
  ASSERT_EQ(run_cli("mesh generate box " + quote(d.path / "box.stl")).exit_code, 0);
  for (const auto& obj : {bracket, d.path / "box.stl"}) {
    ASSERT_EQ(run_cli("grasps plan " + quote(obj) +
                      " --hand franka_hand --planner antipodal --n 2 --db " + quote(db))
                  .exit_code,
              0);
  }
  auto r = run_cli("grasps export --db " + quote(db) + " --format acronym --out " +
                   quote(d.path / "x.h5"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the selection holds 2 objects and 1 hands"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.path / "x.h5"));
  r = run_cli("grasps export --db " + quote(db) + " --format acronym --object box");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("give --out FILE.h5"), std::string::npos) << r.err;
  r = run_cli("grasps export --db " + quote(db) + " --format acronym --object box --out " + quote(db));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is the database being exported"), std::string::npos) << r.err;

  const auto sim = [&](const fs::path& file) {
    return run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --grasps " + quote(file));
  };
  std::ofstream(d.path / "text.h5") << "not hdf5";
  r = sim(d.path / "text.h5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not an HDF5 file"), std::string::npos) << r.err;
  r = python(d.path, "import h5py, numpy as np\n"
                     "with h5py.File('" + (d.path / "shape.h5").string() + "', 'w') as f:\n"
                     "    f['object/file'] = 'x.obj'\n"
                     "    f['grasps/transforms'] = np.zeros((3, 3, 3))\n"
                     "with h5py.File('" + (d.path / "scaled.h5").string() + "', 'w') as f:\n"
                     "    f['object/file'] = 'x.obj'\n"
                     "    f['grasps/transforms'] = np.tile(2 * np.eye(4), (2, 1, 1))\n"
                     "with h5py.File('" + (d.path / "nofile.h5").string() + "', 'w') as f:\n"
                     "    f['grasps/transforms'] = np.tile(np.eye(4), (2, 1, 1))\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = sim(d.path / "shape.h5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("grasps/transforms has shape (3, 3, 3); (N, 4, 4) expected"),
            std::string::npos)
      << r.err;
  r = sim(d.path / "scaled.h5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("grasps/transforms[0]: not a rigid transform"), std::string::npos) << r.err;
  r = sim(d.path / "nofile.h5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no object/file; not an ACRONYM-style grasp file"), std::string::npos)
      << r.err;
}

TEST(CliGraspit, WorldFilesRoundTripAndSimulateAsTheStoredGrasp) {
  ScopedTempDir d;
  const auto db = planned_bracket_db(d.path, 3, 1);
  const auto bracket = kSrc / "data/objects/bracket.stl";
  const auto out = d.path / "worlds";
  auto r = run_cli("grasps export --db " + quote(db) + " --format graspit --out " + quote(out) +
                   " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["count"], 3);
  const auto listed = json::parse(run_cli("grasps list --json --db " + quote(db)).out)["grasps"];
  for (const auto& g : listed) {
    const auto id = g["id"].get<long>();
    const auto file = out / ("bracket_" + std::to_string(id) + ".xml");
    std::ifstream in(file);
    ASSERT_TRUE(in) << file;
    const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto w = db::parse_graspit_world(xml, file.string());
    EXPECT_EQ(w.object_file, bracket.string());
    EXPECT_EQ(w.robot_file, "models/robots/franka_hand/franka_hand.xml");
    const auto shown = json::parse(
        run_cli("grasps show " + std::to_string(id) + " --json --db " + quote(db)).out);
    // franka_hand: one prismatic finger joint, in mm; the TCP 0.1034 m along the palm's z.
    ASSERT_EQ(w.dof_values.size(), 1u);
    EXPECT_NEAR(w.dof_values[0], 1000 * shown["final_q"][0].get<double>(), 1e-9);
    const Eigen::Vector3d tcp = w.robot_pose * Eigen::Vector3d(0, 0, 0.1034);
    const auto& p = shown["pose"]["position"];
    EXPECT_NEAR(tcp.x(), p["x"].get<double>(), 1e-12);
    EXPECT_NEAR(tcp.y(), p["y"].get<double>(), 1e-12);
    EXPECT_NEAR(tcp.z(), p["z"].get<double>(), 1e-12);
    // Written again from what was read and parsed: the same world.
    const auto again = db::parse_graspit_world(db::write_graspit_world(w), "again");
    EXPECT_EQ(again.dof_values, w.dof_values);
    EXPECT_TRUE(again.robot_pose.isApprox(w.robot_pose, 1e-14));
    EXPECT_EQ(again.object_file, w.object_file);
  }
  // Simulated from the world file: the same outcome as the stored grasp's pose.
  const auto id = listed[0]["id"].get<long>();
  const auto shown =
      json::parse(run_cli("grasps show " + std::to_string(id) + " --json --db " + quote(db)).out);
  const std::string pose = pose_arg(shown["pose"]);
  const auto a = json::parse(run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --grasps " +
                                     quote(out / ("bracket_" + std::to_string(id) + ".xml")) + " --json")
                                 .out)["results"][0];
  const auto b = json::parse(run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --pose '" +
                                     pose + "' --json")
                                 .out)["results"][0];
  EXPECT_EQ(a["holds"], b["holds"]);
  EXPECT_EQ(a["fingers_gripping"], b["fingers_gripping"]);
  EXPECT_NEAR(a["closed_q"][0].get<double>(), b["closed_q"][0].get<double>(), 1e-9);

  // Bad world files are exit 2 naming what is wrong.
  const auto bad = [&](const std::string& text, const std::string& message) {
    std::ofstream(d.path / "w.xml") << text;
    const auto res = run_cli("sim grasp " + quote(bracket) + " --hand franka_hand --grasps " +
                             quote(d.path / "w.xml"));
    EXPECT_EQ(res.exit_code, 2) << text;
    EXPECT_NE(res.err.find(message), std::string::npos) << text << "\n" << res.err;
  };
  bad("<robot/>", "no <world> element; not a GraspIt! world file");
  bad("<world><robot><filename>r.xml</filename></robot></world>", "needs a <graspableBody> and a <robot>");
  bad("<world><graspableBody><filename>o</filename></graspableBody><robot><filename>r</filename>"
      "<transform><fullTransform>(2 0 0 0)[0 0 0]</fullTransform></transform></robot></world>",
      "fullTransform's quaternion is not unit");
  bad("<world><graspableBody><filename>o</filename></graspableBody><robot><filename>r</filename>"
      "<transform><translation>0 0 1</translation></transform></robot></world>",
      "<transform> without <fullTransform>");
  r = run_cli("grasps export --db " + quote(db) + " --format graspit");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("give --out FOLDER"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pickplan::testing
