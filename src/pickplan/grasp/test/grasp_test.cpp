#include "pickplan/grasp/grasp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace pickplan::grasp {
namespace {

TEST(GraspDistinct, OneCentimetreOrFifteenDegrees) {
  Pose a = Pose::Identity();
  Pose b = a;
  b.translation() = Vec3(0.0099, 0, 0);
  EXPECT_FALSE(distinct(a, b));
  b.translation() = Vec3(0.0101, 0, 0);
  EXPECT_TRUE(distinct(a, b));
  Pose c = a;
  c.linear() = Eigen::AngleAxisd(14.9 * M_PI / 180, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  EXPECT_FALSE(distinct(a, c));
  EXPECT_NEAR(pose_distance(a, c).rotation, 14.9 * M_PI / 180, 1e-12);
  c.linear() = Eigen::AngleAxisd(15.1 * M_PI / 180, Vec3(0, 0, 1)).toRotationMatrix();
  EXPECT_TRUE(distinct(a, c));
}

}  // namespace
}  // namespace pickplan::grasp
