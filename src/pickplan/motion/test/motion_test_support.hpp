#pragma once
// Test robots and scenes for the motion tests: a planar 3-link arm written here (no shared
// data needed), checkers that reject on command, and the MBM problems of ../shared/data.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "pickplan/collision/checker.hpp"
#include "pickplan/collision/scene.hpp"
#include "pickplan/robot/robot_model.hpp"
#include "test_support.hpp"

namespace pickplan::motion::testing {

/// Three revolute joints about z in a row (links 0.4, 0.4, 0.3 m long boxes); the last
/// joint continuous when `continuous_last`.
inline robot::RobotModel planar_arm(bool continuous_last = false) {
  const char* j3type = continuous_last ? "continuous" : "revolute";
  std::string xml = R"(<robot name="planar3">
  <link name="base"/>
  <link name="l1"><collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.05 0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="2" effort="1"/></joint>
  <joint name="j3" type=")";
  xml += j3type;
  xml += R"("><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="3" effort="1"/></joint>
</robot>)";
  return robot::parse_urdf(xml, "planar3.urdf", ".");
}

/// Two posts the arm must swing around: one at (0.6, 0.35), one at (0.6, -0.35).
inline collision::Scene posts() {
  collision::Scene s;
  collision::SceneObject o;
  o.name = "posts";
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(0.6, 0.35, 0);
  o.shapes.push_back(collision::Shape::cylinder(0.06, 0.5, p));
  p.translation() = Eigen::Vector3d(0.6, -0.35, 0);
  o.shapes.push_back(collision::Shape::cylinder(0.06, 0.5, p));
  s.objects.push_back(o);
  return s;
}

/// A checker that calls every configuration free except where `blocked` says otherwise;
/// optionally sleeps per call to make a planner slow.
class FunctionChecker final : public collision::CollisionChecker {
 public:
  FunctionChecker(int dof, std::function<bool(std::span<const double>)> blocked)
      : CollisionChecker(dof), blocked_(std::move(blocked)) {}
  std::size_t calls = 0;

 protected:
  bool do_in_collision(std::span<const double> q) override {
    ++calls;
    return blocked_(q);
  }

 private:
  std::function<bool(std::span<const double>)> blocked_;
};

/// The MBM problems of `robot` ("panda", "ur5") extracted once per process; empty path
/// when the shared data is missing.
inline std::filesystem::path mbm_dir(const std::string& robot) {
  static std::map<std::string, std::filesystem::path> dirs;
  auto& d = dirs[robot];
  if (!d.empty()) return d;
  const auto tarball =
      ::pickplan::testing::shared_data() / "motion/mbm" / (robot + "_problems.tar.bz2");
  if (!std::filesystem::exists(tarball)) return {};
  d = std::filesystem::temp_directory_path() /
      ("pickplan-motion-mbm-" + robot + "-" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  const std::string cmd = "tar -xjf '" + tarball.string() + "' -C '" + d.string() + "'";
  if (std::system(cmd.c_str()) != 0) return {};
  static struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      for (const auto& [r, p] : dirs) std::filesystem::remove_all(p, ec);
    }
  } cleanup;
  return d;
}

}  // namespace pickplan::motion::testing
