// The sphere model cache: a saved model reads back equal; damaged, truncated or foreign files
// are refused; the key follows every input that changes the model.
#include <gtest/gtest.h>

#include <fstream>

#include "pickplan/collision/sphere_cache.hpp"
#include "pickplan/robot/robot_model.hpp"
#include "test_support.hpp"

namespace pickplan::collision {
namespace {

robot::RobotModel two_links(double upper = 2.0) {
  const std::string xml = R"(<robot name="r"><link name="a"><collision><geometry><box size="0.1 0.1 0.4"/></geometry></collision></link>
  <link name="b"><collision><origin xyz="0 0 0.3"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="c"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2" upper=")" +
                          std::to_string(upper) + R"(" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 0.45"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
</robot>)";
  return robot::parse_urdf(xml, "r.urdf", ".");
}

TEST(SphereCache, RoundTripAndRefusals) {
  ::pickplan::testing::ScopedTempDir d;
  const auto model = two_links();
  const auto links = make_robot_bodies(model, {});
  const SphereModel m = generate_sphere_model(model, links);
  ASSERT_FALSE(m.pair_tables.empty());
  const auto path = d.path / "m.bin";
  ASSERT_TRUE(save_sphere_model(m, path));
  const auto back = read_sphere_model(path, model.links.size());
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->link_spheres.size(), m.link_spheres.size());
  for (std::size_t l = 0; l < m.link_spheres.size(); ++l) {
    ASSERT_EQ(back->link_spheres[l].size(), m.link_spheres[l].size());
    for (std::size_t s = 0; s < m.link_spheres[l].size(); ++s) {
      EXPECT_EQ(back->link_spheres[l][s].center, m.link_spheres[l][s].center);
      EXPECT_EQ(back->link_spheres[l][s].radius, m.link_spheres[l][s].radius);
    }
  }
  ASSERT_EQ(back->pair_tables.size(), m.pair_tables.size());
  EXPECT_EQ(back->pair_tables[0].free, m.pair_tables[0].free);
  EXPECT_EQ(back->pair_tables[0].exact, m.pair_tables[0].exact);
  EXPECT_EQ(back->pair_tables[0].q, m.pair_tables[0].q);
  // Another robot's link count, a truncated file, a flipped magic byte, a missing file.
  EXPECT_FALSE(read_sphere_model(path, model.links.size() + 1).has_value());
  const auto size = std::filesystem::file_size(path);
  std::filesystem::copy_file(path, d.path / "short.bin");
  std::filesystem::resize_file(d.path / "short.bin", size - 5);
  EXPECT_FALSE(read_sphere_model(d.path / "short.bin", model.links.size()).has_value());
  std::filesystem::copy_file(path, d.path / "bad.bin");
  {
    std::fstream f(d.path / "bad.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(0);
    f.put('X');
  }
  EXPECT_FALSE(read_sphere_model(d.path / "bad.bin", model.links.size()).has_value());
  EXPECT_FALSE(read_sphere_model(d.path / "none.bin", model.links.size()).has_value());
}

TEST(SphereCache, KeyFollowsTheInputs) {
  const auto model = two_links();
  const auto links = make_robot_bodies(model, {});
  const auto key = sphere_model_key(model, links, {}, {});
  EXPECT_EQ(key.size(), 16u);
  EXPECT_EQ(key, sphere_model_key(two_links(), make_robot_bodies(two_links(), {}), {}, {}));
  const auto other = two_links(1.5);  // a joint limit
  EXPECT_NE(key, sphere_model_key(other, make_robot_bodies(other, {}), {}, {}));
  SphereCoverSettings cover;
  cover.max_overshoot = 0.004;
  EXPECT_NE(key, sphere_model_key(model, links, cover, {}));
  PairTableSettings tables;
  tables.max_evaluations = 1000;
  EXPECT_NE(key, sphere_model_key(model, links, {}, tables));
  AllowedCollisionMatrix acm;
  acm.allow(0, 2);
  EXPECT_NE(key, sphere_model_key(model, make_robot_bodies(model, acm), {}, {}));
}

}  // namespace
}  // namespace pickplan::collision
