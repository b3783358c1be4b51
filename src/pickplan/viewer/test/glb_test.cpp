// The GLB writer: a valid glTF 2.0 binary (header, chunk lengths and alignment, accessor
// counts and bounds), read back by an independent parse; the viewer's scene content.
#include "pickplan/viewer/glb.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/viewer/shapes.hpp"
#include "pickplan/viewer/view_scene.hpp"

namespace pickplan::viewer {
namespace {

using nlohmann::json;

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

MeshArrays triangle() {
  return {{0, 0, 0, 1, 0, 0, 0, 2, 0}, {0, 0, 1, 0, 0, 1, 0, 0, 1}, {0, 1, 2}};
}

TEST(ViewGlb, HeaderAndChunksFollowTheSpec) {
  GltfBuilder b;
  const int mat = b.add_material({"m", {1, 0, 0, 1}, true});
  const int mesh = b.add_mesh("t", triangle(), mat);
  b.add_node({"n", mesh, {1, 2, 3}, {0, 0, 0, 1}, {{"k", 7}}});
  const std::string glb = b.glb();
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(std::memcmp(glb.data(), "glTF", 4), 0);
  EXPECT_EQ(u32(glb, 4), 2u);
  EXPECT_EQ(u32(glb, 8), glb.size());
  const std::uint32_t json_len = u32(glb, 12);
  EXPECT_EQ(std::memcmp(glb.data() + 16, "JSON", 4), 0);
  EXPECT_EQ(json_len % 4, 0u);
  const std::size_t bin_at = 20 + json_len;
  const std::uint32_t bin_len = u32(glb, bin_at);
  EXPECT_EQ(std::memcmp(glb.data() + bin_at + 4, "BIN\0", 4), 0);
  EXPECT_EQ(bin_len % 4, 0u);
  EXPECT_EQ(bin_at + 8 + bin_len, glb.size());
  // 3 positions + 3 normals (36 bytes each) + 3 indices (12 bytes).
  EXPECT_EQ(bin_len, 36u + 36u + 12u);
  const json j = json::parse(glb.substr(20, json_len));
  EXPECT_EQ(j["asset"]["version"], "2.0");
  EXPECT_EQ(j["buffers"][0]["byteLength"], bin_len);
  EXPECT_EQ(j["nodes"][0]["extras"]["k"], 7);
  EXPECT_EQ(j["extensionsUsed"][0], "KHR_materials_unlit");
}

TEST(ViewGlb, RoundTripsAccessorsAndBounds) {
  GltfBuilder b;
  const int mat = b.add_material({"m"});
  const auto box = flat_arrays(geometry::make_box({1, 2, 3}));
  const int mesh = b.add_mesh("box", box, mat);
  const int variant = b.add_mesh_variant(mesh, b.add_material({"other"}));
  const int parent = b.add_node({"p", mesh, {0, 0, 0}, {0, 0, 0, 1}, {}});
  const int child = b.add_node({"c", variant, {0, 0, 0}, {0, 0, 0, 1}, {}});
  b.add_child(parent, child);
  b.set_scene_extras({{"hello", "world"}});
  const ParsedGlb p = parse_glb(b.glb());
  const auto& prim = p.gltf["meshes"][0]["primitives"][0];
  const int pos = prim["attributes"]["POSITION"], idx = prim["indices"];
  EXPECT_EQ(p.gltf["accessors"][pos]["count"], 36);  // 12 triangles, 3 own vertices each
  const auto positions = read_float_accessor(p, pos);
  const auto indices = read_index_accessor(p, idx);
  ASSERT_EQ(positions.size(), 36u);
  ASSERT_EQ(indices.size(), 36u);
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(positions[i][k], box.positions[3 * i + k]);
  EXPECT_EQ(p.gltf["accessors"][pos]["max"], json({0.5, 1.0, 1.5}));
  EXPECT_EQ(p.gltf["accessors"][pos]["min"], json({-0.5, -1.0, -1.5}));
  // The variant shares the arrays, with its own material.
  EXPECT_EQ(p.gltf["meshes"][1]["primitives"][0]["indices"], idx);
  EXPECT_EQ(p.gltf["meshes"][1]["primitives"][0]["material"], 1);
  EXPECT_EQ(p.gltf["scenes"][0]["nodes"], json({0}));  // the child is not a root
  EXPECT_EQ(p.gltf["nodes"][0]["children"], json({1}));
  EXPECT_EQ(p.gltf["scenes"][0]["extras"]["hello"], "world");
}

TEST(ViewGlb, AnimationTracksHaveOneKeyPerTime) {
  GltfBuilder b;
  const int n = b.add_node({"n", -1, {0, 0, 0}, {0, 0, 0, 1}, {}});
  b.add_animation("a", {{n,
                         {0, 0.5f, 1},
                         {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}},
                         {{0, 0, 0, 1}, {0, 0, 0, 1}, {0, 0, 0, 1}}}});
  const ParsedGlb p = parse_glb(b.glb());
  const auto& a = p.gltf["animations"][0];
  ASSERT_EQ(a["channels"].size(), 2u);
  for (const auto& s : a["samplers"]) {
    EXPECT_EQ(p.gltf["accessors"][s["input"].get<int>()]["count"], 3);
    EXPECT_EQ(p.gltf["accessors"][s["output"].get<int>()]["count"], 3);
  }
  EXPECT_EQ(p.gltf["accessors"][a["samplers"][0]["input"].get<int>()]["max"], json({1.0}));
  EXPECT_FLOAT_EQ(read_float_accessor(p, a["samplers"][0]["output"])[2][0], 2.f);
}

TEST(ViewGlb, BadInputIsAnInputError) {
  GltfBuilder b;
  const int mat = b.add_material({"m"});
  MeshArrays bad = triangle();
  bad.indices[2] = 3;
  EXPECT_THROW(b.add_mesh("bad", bad, mat), InputError);
  bad = triangle();
  bad.positions[0] = std::nanf("");
  EXPECT_THROW(b.add_mesh("nan", bad, mat), InputError);
  EXPECT_THROW(b.add_mesh("nomat", triangle(), 5), InputError);
  EXPECT_THROW(b.add_node({"q", -1, {0, 0, 0}, {0, 0, 0, 2}, {}}), InputError);
  std::string glb = b.glb();
  EXPECT_THROW(parse_glb(glb.substr(0, glb.size() - 4)), InputError);  // length mismatch
  glb[0] = 'x';
  EXPECT_THROW(parse_glb(glb), InputError);
}

TEST(ViewGlb, Base64MatchesRfc4648) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

TEST(ViewScene, ColourRampRunsRedYellowGreenAndGreyForNull) {
  EXPECT_EQ(hex_color(epsilon_color(0, 0.2)), "#d6301f");
  EXPECT_EQ(hex_color(epsilon_color(0.1, 0.2)), "#ffd933");
  EXPECT_EQ(hex_color(epsilon_color(0.2, 0.2)), "#1a9950");
  EXPECT_EQ(hex_color(epsilon_color(std::nan(""), 0.2)), "#9e9e9e");
}

TEST(ViewScene, ObjectAndSceneAreMeshesWithTheirBounds) {
  const auto mesh = geometry::make_box({0.1, 0.2, 0.3});
  collision::Scene scene;
  scene.objects.push_back(
      {"table", {collision::Shape::box({1, 1, 0.1}, robot::Pose(Eigen::Translation3d(0, 0, -1)))}});
  ViewContent c;
  c.object = &mesh;
  c.object_name = "box";
  c.scene = &scene;
  const ParsedGlb p = parse_glb(build_view_glb(c));
  const auto& meta = p.gltf["scenes"][0]["extras"]["pickplan"];
  EXPECT_EQ(meta["format"], "pickplan-view");
  EXPECT_EQ(meta["object"]["triangles"], 12);
  EXPECT_EQ(meta["scene"]["objects"], json({"table"}));
  EXPECT_NEAR(meta["bounds"]["min"][2].get<double>(), -1.05, 1e-6);  // float vertices
  EXPECT_NEAR(meta["object_bounds"]["max"][1].get<double>(), 0.1, 1e-6);
  EXPECT_FALSE(meta.contains("grasps"));
  EXPECT_THROW(build_view_glb(ViewContent{}), InputError);  // nothing to show
}

}  // namespace
}  // namespace pickplan::viewer
