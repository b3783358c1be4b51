// `grasps export` writes grasps as MoveIt expects them: grasp_pose is the link the hand is
// mounted on (the hand file's mount:), the postures use the robot's joint names, with headers,
// post_place_retreat and the object's name in the planning scene (--object-name).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kBracket = quote(kSrc / "data/objects/bracket.stl");

Eigen::Isometry3d pose_of(const json& p) {
  const auto& t = p["position"];
  const auto& o = p["orientation"];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(o["w"].get<double>(), o["x"].get<double>(), o["y"].get<double>(),
                                  o["z"].get<double>())
                   .normalized()
                   .toRotationMatrix();
  T.translation() =
      Eigen::Vector3d(t["x"].get<double>(), t["y"].get<double>(), t["z"].get<double>());
  return T;
}

struct Exported {
  ScopedTempDir dir;
  std::string db;
  explicit Exported(const std::string& hand) : db(quote(dir.path / "g.db")) {
    const auto r = run_cli("grasps plan " + kBracket + " --hand " + hand +
                           " --planner antipodal --n 3 --seed 2 --db " + db);
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  json run(const std::string& flags) const {
    const auto r = run_cli("grasps export --db " + db + " " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out);
  }
};

TEST(CliGraspsExport, FrankaHandOnThePandaIsPandaLink8WithPandaFingerJoints) {
  const Exported e("franka_hand");
  const auto doc = e.run("--object-name mustard_1");
  ASSERT_EQ(doc["count"], 3);
  // panda.urdf: panda_link8 → panda_hand is -45° about z, panda_hand → panda_tcp 0.1034 m on z.
  Eigen::Isometry3d link8_to_tcp = Eigen::Isometry3d::Identity();
  link8_to_tcp.linear() = Eigen::AngleAxisd(-M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  link8_to_tcp.translation() = link8_to_tcp.linear() * Eigen::Vector3d(0, 0, 0.1034);
  for (const auto& m : doc["grasps"]) {
    const std::string id = std::to_string(m["pickplan"]["db_id"].get<long long>());
    const auto show = json::parse(run_cli("grasps show " + id + " --json --db " + e.db).out);
    // grasps show keeps the TCP; the export's pickplan.tcp_pose is it too.
    const Eigen::Isometry3d tcp = pose_of(show["pose"]);
    EXPECT_EQ(m["pickplan"]["tcp_pose"], show["pose"]);
    const Eigen::Isometry3d link8 = pose_of(m["grasp_pose"]["pose"]);
    EXPECT_LT(((link8 * link8_to_tcp).matrix() - tcp.matrix()).norm(), 1e-9)
        << "grasp_pose is not panda_link8 for TCP\n"
        << tcp.matrix();
    EXPECT_GT((link8.translation() - tcp.translation()).norm(), 0.1);
    EXPECT_EQ(m["pickplan"]["parent_link"], "panda_link8");
    for (const char* p : {"pre_grasp_posture", "grasp_posture"}) {
      const auto& t = m[p];
      EXPECT_EQ(t["joint_names"], (json{"panda_finger_joint1", "panda_finger_joint2"})) << p;
      const auto q = t["points"][0]["positions"].get<std::vector<double>>();
      ASSERT_EQ(q.size(), 2u);
      EXPECT_EQ(q[0], q[1]) << "finger_joint2 mimics finger_joint1";
      EXPECT_TRUE(t.contains("header"));
    }
    EXPECT_EQ(m["pre_grasp_posture"]["points"][0]["positions"][0], 0.04);
    // Headers name the object as given, with a stamp; the place retreat is there.
    EXPECT_EQ(m["grasp_pose"]["header"]["frame_id"], "mustard_1");
    EXPECT_EQ(m["grasp_pose"]["header"]["stamp"], (json{{"sec", 0}, {"nanosec", 0}}));
    EXPECT_EQ(m["pre_grasp_approach"]["direction"]["header"]["frame_id"], "mustard_1");
    EXPECT_EQ(m["allowed_touch_objects"], json::array({"mustard_1"}));
    ASSERT_TRUE(m.contains("post_place_retreat"));
    EXPECT_EQ(m["post_place_retreat"]["direction"]["vector"],
              m["post_grasp_retreat"]["direction"]["vector"]);
    EXPECT_DOUBLE_EQ(m["post_place_retreat"]["desired_distance"].get<double>(), 0.10);
  }
  // Without --object-name the stored name (the mesh's stem).
  EXPECT_EQ(e.run("")["grasps"][0]["grasp_pose"]["header"]["frame_id"], "bracket");
}

TEST(CliGraspsExport, HandWithoutMountExportsItsPalmLinkAndSaysSo) {
  const Exported e("robotiq_2f85");
  const auto r = run_cli("grasps export --db " + e.db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("has no mount"), std::string::npos) << r.err;
  const auto m = json::parse(r.out)["grasps"][0];
  const auto info = json::parse(run_cli("hand info robotiq_2f85 --json").out);
  EXPECT_EQ(m["pickplan"]["parent_link"], info["tcp"]["parent"]);
  // The palm link sits tcp.position behind the TCP along its z axis.
  const Eigen::Isometry3d tcp = pose_of(m["pickplan"]["tcp_pose"]);
  const Eigen::Isometry3d palm = pose_of(m["grasp_pose"]["pose"]);
  const double z = info["tcp"]["position"]["z"].get<double>();
  EXPECT_LT((palm.translation() + z * tcp.linear().col(2) - tcp.translation()).norm(), 1e-9);
  EXPECT_EQ(m["grasp_posture"]["joint_names"], (json{"pad_joint_left"}));
}

TEST(CliGraspsExport, BadMountInAHandFileNamesTheKey) {
  ScopedTempDir d;
  const std::string good = minimal_hand_yaml(d.path);
  const auto yaml = d.path / "h.yaml";
  for (const auto& [text, part] : std::vector<std::pair<std::string, std::string>>{
           {"mount: {parent_lnk: x}\n",
            "mount.parent_lnk: unknown key (did you mean 'parent_link'?)"},
           {"mount: {pose: {}}\n", "mount.parent_link: missing (required)"},
           {"mount: {parent_link: l8, joints: {finger_jiont1: a}}\n",
            "mount.joints.finger_jiont1: 'finger_jiont1' is not a moving joint"},
           {"mount: {parent_link: l8, joints: {finger_joint1: a, finger_joint2: a}}\n",
            "robot joint 'a' is named twice"},
           {"mount: {parent_link: l8, pose: {position: {x: 0, y: 0, z: 70}}}\n",
            "mount.pose.position: more than 1 m"}}) {
    std::ofstream(yaml) << good + text;
    const auto r = run_cli("hand info " + quote(yaml));
    EXPECT_EQ(r.exit_code, 2) << text;
    EXPECT_NE(r.err.find(part), std::string::npos) << text << "\n" << r.err;
  }
}

}  // namespace
}  // namespace pickplan::testing
