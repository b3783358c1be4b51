// The sphere model cache: a saved model reads back equal; damaged, truncated or foreign files
// are refused; the key follows every input that changes the model.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <memory>

#include "pickplan/collision/sphere_cache.hpp"
#include "pickplan/collision/sphere_model.hpp"
#include "pickplan/geometry/primitives.hpp"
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

// A large mesh's inner cover is kept in the disk cache under its mesh and settings: read back
// bit-identical, refused when damaged (computed again), and moved rigidly to another pose.
TEST(SphereCache, LargeMeshCoversComeBackFromTheDiskCache) {
  ::pickplan::testing::ScopedTempDir d;
  const char* old = std::getenv("PICKPLAN_CACHE_DIR");
  const std::string saved = old ? old : "";
  ::setenv("PICKPLAN_CACHE_DIR", d.path.c_str(), 1);
  const auto mesh = std::make_shared<geometry::TriangleMesh>(geometry::make_icosphere(0.03, 4));
  ASSERT_GE(mesh->num_triangles(), 5000u);
  Pose at = Pose::Identity();
  at.translation() = Vec3(0.1, 0.2, 0.3);
  const Shape shape = Shape::triangle_mesh(mesh, at);
  const auto first = cover_shape(shape, {});
  const auto dir = d.path / "covers";
  ASSERT_TRUE(std::filesystem::exists(dir));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  auto same = [&](const std::vector<Sphere>& a) {
    if (a.size() != first.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (a[i].center != first[i].center || a[i].radius != first[i].radius) return false;
    return true;
  };
  EXPECT_TRUE(same(cover_shape(shape, {})));
  std::filesystem::resize_file(files[0], std::filesystem::file_size(files[0]) - 3);
  EXPECT_TRUE(same(cover_shape(shape, {})));  // the damaged file was ignored and replaced
  Pose turned = at;
  turned.linear() = Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix();
  const auto moved = cover_shape(Shape::triangle_mesh(mesh, turned), {});
  ASSERT_EQ(moved.size(), first.size());
  for (std::size_t i = 0; i < moved.size(); ++i) {
    EXPECT_LT((moved[i].center - turned * (at.inverse() * first[i].center)).norm(), 1e-12);
    EXPECT_EQ(moved[i].radius, first[i].radius);
  }
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
  EXPECT_EQ(n, 1u);
  // Every vertex of the posed mesh lies in a sphere of the moved cover.
  for (const Vec3& v : mesh->vertices()) {
    const Vec3 p = turned * v;
    bool in = false;
    for (const auto& s : moved) in = in || (p - s.center).norm() <= s.radius;
    ASSERT_TRUE(in);
  }
  if (old) {
    ::setenv("PICKPLAN_CACHE_DIR", saved.c_str(), 1);
  } else {
    ::unsetenv("PICKPLAN_CACHE_DIR");
  }
}

}  // namespace
}  // namespace pickplan::collision
