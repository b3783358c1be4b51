#include "pickplan/geometry/mesh_io.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/validate.hpp"
#include "test_support.hpp"

namespace pickplan::geometry {
namespace {

namespace fs = std::filesystem;

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string error_of(const std::string& text, const std::string& ext = "stl") {
  try {
    load_mesh_from_memory(bytes_of(text), ext, {}, "t." + ext);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kTetra = R"(solid tet
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 1 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 0 1
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 1
  vertex 0 1 0
 endloop
endfacet
facet normal 0.577 0.577 0.577
 outer loop
  vertex 1 0 0
  vertex 0 1 0
  vertex 0 0 1
 endloop
endfacet
endsolid tet
)";

TEST(MeshIo, AsciiStlTetrahedron) {
  MeshLoadSettings s;
  s.unit = LengthUnit::kMetre;
  const auto r = load_mesh_from_memory(bytes_of(kTetra), "stl", s);
  EXPECT_EQ(r.format, "stl-ascii");
  EXPECT_EQ(r.mesh.num_triangles(), 4u);
  EXPECT_EQ(r.mesh.num_vertices(), 4u);  // 12 corners merged into 4 points
  EXPECT_EQ(r.file_vertices, 12u);
  EXPECT_TRUE(r.warnings.empty());
  const auto rep = validate_mesh(r.mesh);
  EXPECT_TRUE(rep.solid);
  EXPECT_NEAR(rep.signed_volume, 1.0 / 6.0, 1e-15);
}

TEST(MeshIo, AsciiStlErrorsNameTheLine) {
  std::string four = kTetra;
  four.insert(four.find("  vertex 1 0 0\n endloop"), "  vertex 0 0 0\n");
  const std::string e4 = error_of(four);
  EXPECT_NE(e4.find("t.stl:7:"), std::string::npos) << e4;
  EXPECT_NE(e4.find("more than 3 vertices"), std::string::npos) << e4;

  std::string two = kTetra;
  two.erase(two.find("  vertex 1 0 0\n endloop"), 15);
  EXPECT_NE(error_of(two).find("facet has 2 vertices"), std::string::npos) << error_of(two);

  std::string noend = kTetra;
  noend.erase(noend.find("endsolid"));
  EXPECT_NE(error_of(noend).find("missing 'endsolid'"), std::string::npos);

  std::string nonum = kTetra;
  nonum.replace(nonum.find("normal 0 -1 0"), 13, "normal");
  EXPECT_NE(error_of(nonum).find("needs 3 numbers"), std::string::npos) << error_of(nonum);

  std::string bad = kTetra;
  bad.replace(bad.find("vertex 0 0 1"), 12, "vertex 0 0 x1");
  EXPECT_NE(error_of(bad).find("'x1' is not a number"), std::string::npos) << error_of(bad);

  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_NE(error_of("hello").find("too short"), std::string::npos);
}

TEST(MeshIo, AsciiStlNormalWarnings) {
  std::string nan = kTetra;
  nan.replace(nan.find("normal 0 -1 0"), 13, "normal NaN NaN NaN");
  std::string flip = kTetra;
  flip.replace(flip.find("normal 0 -1 0"), 13, "normal 0 1 0");
  const auto a = load_mesh_from_memory(bytes_of(nan), "stl");
  ASSERT_EQ(a.warnings.size(), 1u);
  EXPECT_NE(a.warnings[0].find("NaN"), std::string::npos);
  const auto b = load_mesh_from_memory(bytes_of(flip), "stl");
  ASSERT_EQ(b.warnings.size(), 1u);
  EXPECT_NE(b.warnings[0].find("against the vertex winding"), std::string::npos);
}

std::string binary_stl(const TriangleMesh& m, std::uint32_t declared) {
  std::string s(80, '\0');
  s.replace(0, 5, "solid");  // a header starting with "solid" must not fool the reader
  s.append(reinterpret_cast<const char*>(&declared), 4);
  for (std::size_t f = 0; f < m.num_triangles(); ++f) {
    float buf[12] = {};
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) buf[3 + 3 * k + i] = static_cast<float>(m.corner(f, k)[i]);
    }
    s.append(reinterpret_cast<const char*>(buf), 48);
    s.append(2, '\0');
  }
  return s;
}

TEST(MeshIo, BinaryStlAndTruncation) {
  const auto box = make_box(Vec3(10, 20, 30));  // "mm"
  const std::string good = binary_stl(box, 12);
  const auto r = load_mesh_from_memory(bytes_of(good), "stl");
  EXPECT_EQ(r.format, "stl-binary");
  EXPECT_EQ(r.unit_assumed, LengthUnit::kMillimetre);
  EXPECT_TRUE(r.unit_guessed);
  EXPECT_FALSE(r.unit_note.empty());
  EXPECT_NEAR(r.mesh.bounds().extent().z(), 0.03, 1e-9);
  EXPECT_TRUE(validate_mesh(r.mesh).solid);

  const std::string wrong_count = binary_stl(box, 13);
  EXPECT_NE(error_of(wrong_count).find("declares 13 triangles"), std::string::npos)
      << error_of(wrong_count);
  const std::string truncated = good.substr(0, good.size() - 7);
  EXPECT_NE(error_of(truncated).find("truncated"), std::string::npos);
}

TEST(MeshIo, ExplicitUnitsScale) {
  const auto box = make_box(Vec3(10, 20, 30));
  const std::string s = binary_stl(box, 12);
  for (auto [u, f] : {std::pair{LengthUnit::kMetre, 1.0},
                      {LengthUnit::kCentimetre, 0.01},
                      {LengthUnit::kMillimetre, 0.001},
                      {LengthUnit::kInch, 0.0254}}) {
    MeshLoadSettings st;
    st.unit = u;
    const auto r = load_mesh_from_memory(bytes_of(s), "stl", st);
    EXPECT_FALSE(r.unit_guessed);
    EXPECT_NEAR(r.mesh.bounds().extent().y(), 20 * f, 1e-12);
  }
  EXPECT_EQ(parse_length_unit("MM"), LengthUnit::kMillimetre);
  EXPECT_THROW(parse_length_unit("furlong"), InputError);
}

TEST(MeshIo, RoundTripEveryWriter) {
  pickplan::testing::ScopedTempDir tmp;
  const auto torus = make_torus(0.05, 0.01, 24, 12);
  for (const char* ext : {"stl", "obj", "ply", "off"}) {
    const fs::path p = tmp.path / (std::string("torus.") + ext);
    save_mesh(torus, p, LengthUnit::kMillimetre);
    MeshLoadSettings st;
    st.unit = LengthUnit::kMillimetre;
    const auto r = load_mesh(p, st);
    EXPECT_EQ(r.mesh.num_triangles(), torus.num_triangles()) << ext;
    EXPECT_EQ(r.mesh.num_vertices(), torus.num_vertices()) << ext;
    const auto rep = validate_mesh(r.mesh);
    EXPECT_TRUE(rep.solid) << ext;
    const double tol = std::string(ext) == "stl" ? 1e-8 : 1e-12;  // STL stores float32
    EXPECT_NEAR(r.mesh.bounds().max.x(), torus.bounds().max.x(), tol) << ext;
  }
  EXPECT_THROW(save_mesh(torus, tmp.path / "t.xyz"), InputError);
  EXPECT_THROW(save_mesh(torus, tmp.path / "missing-dir" / "t.stl"), InputError);
}

TEST(MeshIo, ObjPolygonsAreTriangulatedAndUnitGuessed) {
  const std::string obj =
      "v 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nv 0 0 100\nv 100 0 100\nv 100 100 100\n"
      "v 0 100 100\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  const auto r = load_mesh_from_memory(bytes_of(obj), "obj");
  EXPECT_EQ(r.mesh.num_triangles(), 12u);
  EXPECT_EQ(r.unit_assumed, LengthUnit::kMillimetre);  // 173 units across: not metres
  const auto rep = validate_mesh(r.mesh);
  EXPECT_TRUE(rep.solid);
  EXPECT_NEAR(rep.signed_volume, 1e-3, 1e-12);
}

TEST(MeshIo, OffThroughAssimp) {
  const std::string off =
      "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const auto r = load_mesh_from_memory(bytes_of(off), "off");
  EXPECT_EQ(r.mesh.num_triangles(), 4u);
  EXPECT_EQ(r.unit_assumed, LengthUnit::kMetre);
  EXPECT_TRUE(validate_mesh(r.mesh).solid);
}

TEST(MeshIo, MissingEmptyAndUnknownFiles) {
  pickplan::testing::ScopedTempDir tmp;
  auto msg = [](const fs::path& p) {
    try {
      load_mesh(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg(tmp.path / "nope.stl").find("no such file"), std::string::npos);
  EXPECT_NE(msg(tmp.path).find("is a directory"), std::string::npos);
  std::ofstream(tmp.path / "empty.obj").close();
  EXPECT_NE(msg(tmp.path / "empty.obj").find("empty"), std::string::npos);
  std::ofstream(tmp.path / "x.qqq") << "hello";
  EXPECT_NE(msg(tmp.path / "x.qqq").find("unknown mesh format"), std::string::npos);
  std::ofstream(tmp.path / "noext") << "hello";
  EXPECT_NE(msg(tmp.path / "noext").find("no file extension"), std::string::npos);
  std::ofstream(tmp.path / "garbage.obj") << "this is not an obj file\n";
  EXPECT_FALSE(msg(tmp.path / "garbage.obj").empty());
}

}  // namespace
}  // namespace pickplan::geometry

namespace pickplan::geometry {
namespace {

// Found by the fuzzer: this PLY makes assimp 5.2.5 abort (ai_assert in TriangulateProcess).
// The import runs in a child process, so it must come back as an InputError.
TEST(MeshIo, ImporterCrashBecomesInputError) {
  static const char kPly[] =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n\x01\x00\x01|3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string ply(kPly, sizeof(kPly) - 1);
  ASSERT_EQ(ply.back(), '\n');
  std::string msg;
  try {
    load_mesh_from_memory(bytes_of(ply), "ply", {}, "crash.ply");
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("crash.ply"), std::string::npos) << msg;
  EXPECT_NE(msg.find("malformed"), std::string::npos) << msg;
}

}  // namespace
}  // namespace pickplan::geometry
