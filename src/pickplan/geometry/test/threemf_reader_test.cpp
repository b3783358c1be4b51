// pickplan's own 3MF reader: the same meshes as assimp's 3MF importer on packages built in
// memory (plain meshes, build items with transforms, components, nested components, prefixed
// namespaces, units), known answers (volumes, bounds, transforms, mirroring, p:path parts),
// every error it reports, its budgets, and 3DBenchy from the shared data.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/readers.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/validate.hpp"
#include "test_support.hpp"
#include "zip_writer.hpp"

namespace pickplan::geometry {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCoreNs = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02";

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}

// --- building 3MF packages ------------------------------------------------------------------

/// A package holding `model` as its root part (3D/3dmodel.model) and `extra` parts.
std::string package(const std::string& model,
                    std::vector<std::pair<std::string, std::string>> extra = {},
                    bool compress = true) {
  std::vector<std::pair<std::string, std::string>> parts = {
      {"[Content_Types].xml", testing::threemf_content_types()},
      {"_rels/.rels", testing::threemf_rels()},
      {"3D/3dmodel.model", model}};
  for (auto& e : extra) parts.push_back(std::move(e));
  return testing::make_zip(parts, compress);
}

/// A <model> in the default core namespace holding `body` (<resources> and <build>).
std::string model(const std::string& body, const std::string& attrs = "unit=\"millimeter\"") {
  return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model ") + attrs +
         " xml:lang=\"en-US\" xmlns=\"" + kCoreNs + "\">\n" + body + "</model>\n";
}

/// An axis-aligned cube of edge `s` with its low corner at (x, y, z), outward-facing.
std::string cube_mesh(double s = 1, double x = 0, double y = 0, double z = 0) {
  std::string m = "<mesh><vertices>\n";
  for (int i = 0; i < 8; ++i) {
    m += "<vertex x=\"" + num(x + s * (i & 1)) + "\" y=\"" + num(y + s * ((i >> 1) & 1)) +
         "\" z=\"" + num(z + s * ((i >> 2) & 1)) + "\"/>\n";
  }
  m += "</vertices><triangles>\n";
  static constexpr int kTris[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6},
                                       {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},
                                       {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  for (const auto& t : kTris) {
    m += "<triangle v1=\"" + std::to_string(t[0]) + "\" v2=\"" + std::to_string(t[1]) + "\" v3=\"" +
         std::to_string(t[2]) + "\"/>\n";
  }
  return m + "</triangles></mesh>";
}

/// A tetrahedron with corners at 0 and `s` on each axis, outward-facing.
std::string tet_mesh(double s = 10) {
  const std::string v = num(s);
  return "<mesh><vertices><vertex x=\"0\" y=\"0\" z=\"0\"/><vertex x=\"" + v +
         "\" y=\"0\" z=\"0\"/><vertex x=\"0\" y=\"" + v +
         "\" z=\"0\"/><vertex x=\"0\" y=\"0\" z=\"" + v +
         "\"/></vertices><triangles><triangle v1=\"0\" v2=\"2\" v3=\"1\"/><triangle v1=\"0\" "
         "v2=\"1\" v3=\"3\"/><triangle v1=\"0\" v2=\"3\" v3=\"2\"/><triangle v1=\"1\" v2=\"2\" "
         "v3=\"3\"/></triangles></mesh>";
}

std::string object(int id, const std::string& content) {
  return "<object id=\"" + std::to_string(id) + "\" type=\"model\">" + content + "</object>\n";
}

/// <components> of (objectid, transform) pairs; an empty transform is left out.
std::string components(const std::vector<std::pair<int, std::string>>& refs) {
  std::string c = "<components>";
  for (const auto& [id, xf] : refs) {
    c += "<component objectid=\"" + std::to_string(id) + "\"" +
         (xf.empty() ? std::string() : " transform=\"" + xf + "\"") + "/>";
  }
  return c + "</components>";
}

std::string build(const std::vector<std::pair<int, std::string>>& items) {
  std::string b = "<build>";
  for (const auto& [id, xf] : items) {
    b += "<item objectid=\"" + std::to_string(id) + "\"" +
         (xf.empty() ? std::string() : " transform=\"" + xf + "\"") + "/>";
  }
  return b + "</build>\n";
}

std::string resources(const std::string& objects) {
  return "<resources>\n" + objects + "</resources>\n";
}

// --- loading --------------------------------------------------------------------------------

MeshLoadResult load(const std::string& pkg, const MeshLoadSettings& s = {}) {
  return load_mesh_from_memory(bytes_of(pkg), "3mf", s, "t.3mf");
}

std::string error_of(const std::string& pkg) {
  try {
    load(pkg);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_HAS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "in: " << (text)

double scale_of(const std::vector<Vec3>& v) {
  double s = 1e-300;
  for (const auto& p : v) s = std::max(s, p.cwiseAbs().maxCoeff());
  return s;
}

bool near(const Vec3& a, const Vec3& b, double scale) {
  return (a - b).cwiseAbs().maxCoeff() <= 1e-9 * scale;
}

// Every triangle as its three corners, starting at the lexicographically smallest (the
// orientation kept), sorted: the geometry independent of vertex numbering and merging.
using Corners = std::array<std::array<double, 3>, 3>;
std::vector<Corners> triangle_set(const std::vector<Vec3>& v, const std::vector<Tri>& t,
                                  double scale) {
  std::vector<Corners> out;
  for (const auto& f : t) {
    Corners c;
    for (int k = 0; k < 3; ++k)
      c[k] = {v[f[k]].x() * scale, v[f[k]].y() * scale, v[f[k]].z() * scale};
    const int first = static_cast<int>(std::min_element(c.begin(), c.end()) - c.begin());
    std::rotate(c.begin(), c.begin() + first, c.end());
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The native reader and assimp read `pkg` (assimp reads `for_assimp` when given) to the same
// mesh: raw (in file units, vertex by vertex) and after loading (in metres).
void expect_same_as_assimp(const std::string& pkg, const std::string& for_assimp = "") {
  const auto native = detail::read_3mf(bytes_of(pkg), "t.3mf");
  const auto other = detail::read_with_assimp("", bytes_of(for_assimp.empty() ? pkg : for_assimp),
                                              "3mf", "t.3mf", {});
  ASSERT_EQ(native.triangles.size(), other.triangles.size());
  ASSERT_EQ(native.vertices.size(), other.vertices.size());
  EXPECT_EQ(native.unit_metres, other.unit_metres);
  const double s = scale_of(native.vertices);
  for (std::size_t i = 0; i < native.vertices.size(); ++i) {
    ASSERT_TRUE(near(native.vertices[i], other.vertices[i], s))
        << "vertex " << i << ": " << native.vertices[i].transpose() << " vs "
        << other.vertices[i].transpose();
  }
  EXPECT_EQ(native.triangles, other.triangles);

  const auto r = load(pkg);
  EXPECT_EQ(r.mesh.num_triangles(), other.triangles.size());
  const double unit = other.unit_metres;
  const auto a = triangle_set(r.mesh.vertices(), r.mesh.triangles(), 1.0);
  const auto b = triangle_set(other.vertices, other.triangles, unit);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 p(a[i][k][0], a[i][k][1], a[i][k][2]), q(b[i][k][0], b[i][k][1], b[i][k][2]);
      ASSERT_TRUE(near(p, q, s * unit)) << "triangle " << i << " corner " << k;
    }
  }
  Aabb box;
  for (const auto& v : other.vertices) box.extend(v * unit);
  EXPECT_TRUE(near(r.mesh.bounds().min, box.min, s * unit));
  EXPECT_TRUE(near(r.mesh.bounds().max, box.max, s * unit));
}

// --- the same as assimp -----------------------------------------------------------------------

TEST(MeshIoThreeMf, PlainMeshIsTheSameAsAssimp) {
  expect_same_as_assimp(package(model(resources(object(1, cube_mesh(10))) + build({{1, ""}}))));
  expect_same_as_assimp(
      package(model(resources(object(1, tet_mesh(20))) + build({{1, ""}})), {}, false));
}

TEST(MeshIoThreeMf, TwoBuildItemsWithTransformsAreTheSameAsAssimp) {
  // A translation; a rotation by 90 degrees about z with a scale of 2 and a translation.
  expect_same_as_assimp(
      package(model(resources(object(1, cube_mesh(10)) + object(2, tet_mesh(4))) +
                    build({{1, "1 0 0 0 1 0 0 0 1 30 0 0"}, {2, "0 2 0 -2 0 0 0 0 2 5 6 7"}}))));
}

TEST(MeshIoThreeMf, ComponentsAreTheSameAsAssimp) {
  const std::string res =
      object(1, cube_mesh(10)) + object(2, tet_mesh(5)) +
      object(3, components(
                    {{1, "1 0 0 0 1 0 0 0 1 0 0 20"}, {2, ""}, {1, "0 0 1 0 1 0 -1 0 0 40 0 0"}}));
  expect_same_as_assimp(package(model(resources(res) + build({{3, ""}}))));
  expect_same_as_assimp(package(model(resources(res) + build({{3, "1 0 0 0 1 0 0 0 1 0 50 0"}}))));
}

TEST(MeshIoThreeMf, NestedComponentsAreTheSameAsAssimp) {
  const std::string res =
      object(1, cube_mesh(2)) + object(2, components({{1, "1 0 0 0 1 0 0 0 1 4 0 0"}, {1, ""}})) +
      object(3, components({{2, "0 1 0 -1 0 0 0 0 1 0 8 0"}, {1, "2 0 0 0 2 0 0 0 2 0 0 16"}})) +
      object(4, components({{3, "1 0 0 0 1 0 0 0 1 0 0 0.5"}, {2, "1 0 0 0 1 0 0 0 1 -20 0 0"}}));
  expect_same_as_assimp(package(model(resources(res) + build({{4, "1 0 0 0 1 0 0 0 1 1 2 3"}}))));
  expect_same_as_assimp(package(model(resources(res) + build({{4, ""}, {3, ""}, {1, ""}}))));
}

TEST(MeshIoThreeMf, PrefixedNamespacesReadLikeTheDefaultNamespace) {
  // Every core element with a prefix bound to the core namespace; assimp matches element
  // names as written, so it reads the same model written without the prefix.
  const std::string plain = resources(object(1, cube_mesh(10)) +
                                      object(2, components({{1, "1 0 0 0 1 0 0 0 1 0 0 10"}}))) +
                            build({{2, ""}, {1, "1 0 0 0 1 0 0 0 1 20 0 0"}});
  std::string prefixed;
  for (std::size_t i = 0; i < plain.size(); ++i) {
    prefixed += plain[i];
    if (plain[i] == '<') prefixed += plain[i + 1] == '/' ? "/c:" : "c:";
    if (plain[i] == '<' && plain[i + 1] == '/') ++i;
  }
  const std::string m =
      std::string("<?xml version=\"1.0\"?>\n<c:model unit=\"millimeter\" xmlns:c=\"") + kCoreNs +
      "\">" + prefixed + "</c:model>";
  ASSERT_NE(m.find("<c:vertex x="), std::string::npos) << m;
  expect_same_as_assimp(package(m), package(model(plain)));
  // Elements of another namespace than the <model>'s are not 3MF's: here the core elements
  // are prefixed, and unprefixed copies in the default namespace are skipped.
  const std::string mixed =
      std::string("<c:model xmlns=\"urn:other\" xmlns:c=\"") + kCoreNs + "\" unit=\"millimeter\">" +
      prefixed.substr(0, prefixed.find("<c:build>")) + "<resources><object id=\"9\">" +
      cube_mesh(5) + "</object></resources><c:build><c:item objectid=\"1\"/></c:build></c:model>";
  EXPECT_EQ(load(package(mixed)).mesh.num_triangles(), 12u);
  // A <model> in a misspelt namespace is read as 3MF core, with a warning.
  const std::string misspelt =
      std::string("<model xmlns=\"") + kCoreNs + "/\" unit=\"millimeter\">" + plain + "</model>";
  const auto r = load(package(misspelt));
  EXPECT_EQ(r.mesh.num_triangles(), 24u);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_HAS(r.warnings.front(), "t.3mf: 3D/3dmodel.model: the <model> is in the namespace '" +
                                     std::string(kCoreNs) + "/', not 3MF's core namespace");
}

TEST(MeshIoThreeMf, UnitsAreTheSameAsAssimpAndApplied) {
  for (const char* unit : {"micron", "millimeter", "centimeter", "inch", "foot", "meter"}) {
    SCOPED_TRACE(unit);
    const std::string pkg = package(model(resources(object(1, cube_mesh(2))) + build({{1, ""}}),
                                          std::string("unit=\"") + unit + "\""));
    expect_same_as_assimp(pkg);
    const auto r = load(pkg);
    EXPECT_NE(r.unit_declared.find(unit), std::string::npos) << r.unit_declared;
    EXPECT_FALSE(r.unit_guessed);
  }
  const auto r =
      load(package(model(resources(object(1, cube_mesh(2))) + build({{1, ""}}), "unit=\"inch\"")));
  EXPECT_EQ(r.unit_assumed, LengthUnit::kInch);
  EXPECT_NEAR(r.mesh.bounds().max.x(), 2 * 0.0254, 1e-15);
  const auto none = load(package(model(resources(object(1, cube_mesh(2))) + build({{1, ""}}), "")));
  EXPECT_EQ(none.unit_assumed, LengthUnit::kMillimetre);
  EXPECT_EQ(none.unit_declared, "3MF without a unit attribute (millimetre by the specification)");
}

TEST(MeshIoThreeMf, XmlVariationsReadTheSame) {
  // Comments, processing instructions, a byte-order mark, single quotes, attributes in any
  // order and on several lines, extra attributes, metadata, materials and an extension's
  // elements (slices, whose <s:vertex> are not mesh vertices).
  const std::string messy =
      "\xEF\xBB\xBF<?xml version='1.0' encoding='UTF-8'?>\n<!-- exported by hand -->\n"
      "<model xmlns:s='http://schemas.microsoft.com/3dmanufacturing/slice/2015/07' "
      "xml:lang='en-US'\n   unit = 'millimeter' xmlns='" +
      std::string(kCoreNs) +
      "'>\n<metadata name='Title'>a &lt;cube&gt;</metadata>\n<resources>\n"
      "<basematerials id='5'><base name='PLA' displaycolor='#FF0000'/></basematerials>\n"
      "<s:slicestack id='9' zbottom='0'><s:slice ztop='1'><s:vertices><s:vertex x='7' y='7'/>"
      "</s:vertices><s:polygon startv='0'><s:segment "
      "v2='0'/></s:polygon></s:slice></s:slicestack>\n"
      "<object type='model' pid='5' pindex='0' id='1' name='cube &amp; co'>\n<mesh>\n"
      "<vertices><!-- eight corners -->\n"
      "<vertex z='0' y='0' x='0'/>\n<vertex\n  x='10'\n  y='0'\n  z='0' />\n"
      "<vertex y=\"10\" x=\"0\" z=\"0\"></vertex><vertex x='10' y='10' z='0'/>\n"
      "<vertex x='+0' y='0' z='1e1'/><vertex x='10.0' y='0' z='10'/>\n"
      "<vertex x='0' y='.1e2' z='10'/><vertex x='10' y='10' z='10.'/>\n"
      "</vertices>\n<triangles>\n"
      "<triangle v1='0' v2='2' v3='3' p1='0'/><triangle v3='1' v2='3' v1='0'/>\n"
      "<triangle v1='4' v2='5' v3='7' pid='5'/><triangle v1='4' v2='7' v3='6'/>\n"
      "<triangle v1='0' v2='1' v3='5'/><triangle v1=' 0 ' v2='5' v3='4'/>\n"
      "<triangle v1='2' v2='6' v3='7'/><triangle v1='2' v2='7' v3='3'/>\n"
      "<triangle v1='0' v2='4' v3='6'/><triangle v1='0' v2='6' v3='2'/>\n"
      "<triangle v1='1' v2='3' v3='7'/><triangle v1='1' v2='7' v3='5'/>\n"
      "</triangles>\n</mesh>\n</object>\n</resources>\n<build>\n  <item objectid='1' "
      "partnumber='x'/>\n</build>\n</model>\n";
  const std::string plain = package(model(resources(object(1, cube_mesh(10))) + build({{1, ""}})));
  const auto a = detail::read_3mf(bytes_of(package(messy)), "t.3mf");
  const auto b = detail::read_3mf(bytes_of(plain), "t.3mf");
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.unit_metres, 1e-3);
  EXPECT_TRUE(a.warnings.empty()) << a.warnings.front();
  expect_same_as_assimp(package(messy));
}

// --- known answers --------------------------------------------------------------------------

TEST(MeshIoThreeMf, UnitCubeInMillimetres) {
  const auto r = load(package(model(resources(object(1, cube_mesh(1))) + build({{1, ""}}))));
  EXPECT_EQ(r.format, "3mf");
  EXPECT_EQ(r.mesh.num_triangles(), 12u);
  EXPECT_EQ(r.mesh.num_vertices(), 8u);
  EXPECT_EQ(r.merged_vertices, 0u);
  const auto rep = validate_mesh(r.mesh);
  EXPECT_TRUE(rep.solid);
  const auto mp = compute_mass_properties(r.mesh);
  EXPECT_NEAR(mp.volume, 1e-9, 1e-21);
  EXPECT_NEAR(mp.surface_area, 6e-6, 1e-18);
  EXPECT_TRUE(near(r.mesh.bounds().min, Vec3(0, 0, 0), 1e-3));
  EXPECT_TRUE(near(r.mesh.bounds().max, Vec3(1e-3, 1e-3, 1e-3), 1e-3));
}

TEST(MeshIoThreeMf, TransformsAreRowVectorAffineMatrices) {
  // p' = [x y z 1] . M: the rows m0*, m1*, m2* are the images of the axes, m3* the offset.
  const std::string tet = object(1, tet_mesh(1));
  auto corners = [&](const std::string& xf) {
    return detail::read_3mf(bytes_of(package(model(resources(tet) + build({{1, xf}})))), "t")
        .vertices;
  };
  // 90 degrees about z: x -> y, y -> -x.
  auto v = corners("0 1 0 -1 0 0 0 0 1 0 0 0");
  EXPECT_EQ(v[1], Vec3(0, 1, 0));
  EXPECT_EQ(v[2], Vec3(-1, 0, 0));
  EXPECT_EQ(v[3], Vec3(0, 0, 1));
  v = corners("1 0 0 0 1 0 0 0 1 10 20 30");
  EXPECT_EQ(v[0], Vec3(10, 20, 30));
  EXPECT_EQ(v[1], Vec3(11, 20, 30));
  v = corners("2 0 0 0 3 0 0 0 4 0 0 0");
  EXPECT_EQ(v[3], Vec3(0, 0, 4));
  // A component's transform applies first, then its object's item's.
  const std::string res = tet + object(2, components({{1, "1 0 0 0 1 0 0 0 1 5 0 0"}}));
  v = detail::read_3mf(
          bytes_of(package(model(resources(res) + build({{2, "0 1 0 -1 0 0 0 0 1 0 0 0"}})))), "t")
          .vertices;
  EXPECT_EQ(v[0], Vec3(0, 5, 0));  // (0,0,0) + (5,0,0), then turned
  EXPECT_EQ(v[1], Vec3(0, 6, 0));
}

TEST(MeshIoThreeMf, InstancesAddUpAndMirroringKeepsTheVolumePositive) {
  const std::string res =
      object(1, cube_mesh(1)) +
      object(2, components({{1, "1 0 0 0 1 0 0 0 1 2 0 0"}, {1, "1 0 0 0 1 0 0 0 1 4 0 0"}})) +
      object(3, components({{2, "1 0 0 0 1 0 0 0 1 0 2 0"}, {2, ""}}));
  const auto r = load(package(model(resources(res) + build({{3, ""}}))));
  EXPECT_EQ(r.mesh.num_triangles(), 48u);
  EXPECT_NEAR(compute_mass_properties(r.mesh).volume, 4e-9, 1e-20);
  EXPECT_TRUE(near(r.mesh.bounds().min, Vec3(2e-3, 0, 0), 1e-3));
  EXPECT_TRUE(near(r.mesh.bounds().max, Vec3(5e-3, 3e-3, 1e-3), 1e-3));
  // A mirror (determinant -1) turns the cube's triangles inside out; 3MF keeps the volume's
  // sign, so the winding is reversed. Twice mirrored is not mirrored.
  for (const auto& [xf, x0] : {std::pair<std::string, double>{"-1 0 0 0 1 0 0 0 1 0 0 0", -1e-3},
                               {"1 0 0 0 -1 0 0 0 -1 0 0 0", 0}}) {
    SCOPED_TRACE(xf);
    const auto m = load(package(model(resources(object(1, cube_mesh(1))) + build({{1, xf}}))));
    EXPECT_TRUE(validate_mesh(m.mesh).solid);
    EXPECT_NEAR(compute_mass_properties(m.mesh).volume, 1e-9, 1e-21);
    EXPECT_NEAR(m.mesh.bounds().min.x(), x0, 1e-15);
  }
  const std::string mirrored =
      object(1, cube_mesh(1)) + object(2, components({{1, "-1 0 0 0 1 0 0 0 1 0 0 0"}}));
  const auto m =
      load(package(model(resources(mirrored) + build({{2, "1 0 0 0 -1 0 0 0 1 0 0 0"}}))));
  EXPECT_NEAR(compute_mass_properties(m.mesh).volume, 1e-9, 1e-21);
}

TEST(MeshIoThreeMf, ProductionExtensionPathsReadOtherModelParts) {
  // As Bambu Studio writes them: the root part's objects are components whose p:path names
  // another model part of the package.
  const std::string prod = "http://schemas.microsoft.com/3dmanufacturing/production/2015/06";
  const std::string root =
      std::string("<?xml version=\"1.0\"?>\n<model unit=\"millimeter\" xmlns=\"") + kCoreNs +
      "\" xmlns:p=\"" + prod + "\" requiredextensions=\"p\"><resources>" +
      "<object id=\"7\" p:UUID=\"00000000-0000-0000-0000-000000000001\" type=\"model\">"
      "<components><component p:path=\"/3D/Objects/object_1.model\" objectid=\"1\" "
      "transform=\"1 0 0 0 1 0 0 0 1 0 0 5\"/><component p:path=\"/3D/Objects/object_1.model\" "
      "objectid=\"2\"/></components></object>" +
      object(8, cube_mesh(1)) +
      "</resources><build><item objectid=\"7\" transform=\"1 0 0 0 1 0 0 0 1 100 0 0\"/>"
      "<item objectid=\"8\"/><item objectid=\"1\" p:path=\"/3D/Objects/object_1.model\"/>"
      "</build></model>";
  const std::string part = model(
      resources(object(1, cube_mesh(2)) + object(2, components({{1, "1 0 0 0 1 0 0 0 1 0 3 0"}}))) +
      build({}));
  const auto r = load(package(root, {{"3D/Objects/object_1.model", part}}));
  EXPECT_EQ(r.mesh.num_triangles(), 48u);
  for (const auto& w : r.warnings) EXPECT_EQ(w.find("extension"), std::string::npos) << w;
  EXPECT_NEAR(compute_mass_properties(r.mesh).volume, (3 * 8 + 1) * 1e-9, 1e-19);
  EXPECT_TRUE(near(r.mesh.bounds().max, Vec3(0.102, 0.005, 0.007), 0.1));
  // A part that declares another unit, a missing part, a p:path outside the root part.
  const std::string cm =
      model(resources(object(1, cube_mesh(2)) + object(2, cube_mesh(1))) + build({}),
            "unit=\"centimeter\"");
  EXPECT_HAS(error_of(package(root, {{"3D/Objects/object_1.model", cm}})),
             "t.3mf: 3D/Objects/object_1.model:2: the part declares unit=\"centimeter\" but the "
             "root model part 3D/3dmodel.model unit=\"millimeter\"");
  EXPECT_HAS(
      error_of(package(root)),
      "t.3mf: 3D/3dmodel.model:2: p:path refers to the model part '3D/Objects/object_1.model', "
      "which the package does not hold (it holds the model part(s) 3D/3dmodel.model)");
  const std::string nested =
      std::string("<model unit=\"millimeter\" xmlns=\"") + kCoreNs + "\" xmlns:p=\"" + prod +
      "\"><resources><object id=\"1\"><components><component objectid=\"2\" "
      "p:path=\"/3D/x.model\"/></components></object></resources><build/></model>";
  EXPECT_HAS(error_of(package(root, {{"3D/Objects/object_1.model", nested}})),
             "component 0 of object 1 of 3D/Objects/object_1.model has a p:path, but the 3MF "
             "production extension allows references to other model parts only from the root");
}

TEST(MeshIoThreeMf, WarningsForWhatIsNotRead) {
  const std::string beams = "http://schemas.microsoft.com/3dmanufacturing/beamlattice/2017/02";
  const auto r = load(package(
      model(resources(object(1, cube_mesh(1)) + "<object id=\"2\"/>") + build({{1, ""}, {2, ""}}),
            "unit=\"millimeter\" xmlns:b=\"" + beams + "\" requiredextensions=\"b q\"")));
  EXPECT_EQ(r.mesh.num_triangles(), 12u);
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  EXPECT_HAS(all, "t.3mf: the model requires the 3MF extension " + beams +
                      " (requiredextensions \"b\"), which pickplan does not read");
  EXPECT_HAS(all, "requiredextensions names the prefix 'q', which the <model> does not declare");
  EXPECT_HAS(all, "1 object(s) the build uses have neither a <mesh> nor <components>");
  const auto flat = load(package(model(resources(object(1, cube_mesh(1))) +
                                       build({{1, "1 0 0 0 1 0 0 0 0 0 0 0"}, {1, ""}}))));
  EXPECT_HAS(flat.warnings.front(), "1 transform(s) have determinant 0");
}

// --- errors ---------------------------------------------------------------------------------

TEST(MeshIoThreeMf, MalformedModelsAreInputErrorsNamingTheProblem) {
  const std::string cube = object(1, cube_mesh(1));
  auto tet_with = [](const std::string& from, const std::string& to) {
    std::string m = tet_mesh(1);
    const auto at = m.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return object(3, m.replace(at, from.size(), to));
  };
  const struct {
    std::string model, expected;
  } cases[] = {
      {model(resources(tet_with("v3=\"3\"/></triangles>", "v3=\"9\"/></triangles>")) +
             build({{3, ""}})),
       "t.3mf: 3D/3dmodel.model:4: object 3, triangle 3: v3=\"9\" is beyond the object's 4 "
       "vertices: the file is corrupt; re-export it"},
      {model(resources(tet_with("v2=\"2\" v3=\"1\"", "v2=\"-1\" v3=\"1\"")) + build({{3, ""}})),
       "object 3, triangle 0: v2=\"-1\" is not a vertex index"},
      {model(resources(tet_with("v2=\"2\" v3=\"1\"", "v2=\"4294967298\" v3=\"1\"")) +
             build({{3, ""}})),
       "v2=\"4294967298\" is beyond the object's 4 vertices"},
      {model(resources(tet_with("v2=\"2\" v3=\"1\"", "v3=\"1\"")) + build({{3, ""}})),
       "object 3, triangle 0: v2 is missing"},
      {model(resources(tet_with("y=\"1\"", "y=\"1,5\"")) + build({{3, ""}})),
       "object 3, vertex 2: y=\"1,5\" is not a number: the file is corrupt; re-export it"},
      {model(resources(tet_with("y=\"1\"", "y=\"nan\"")) + build({{3, ""}})),
       "y=\"nan\" is not a number"},
      {model(resources(tet_with("y=\"1\"", "y=\"1e999\"")) + build({{3, ""}})),
       "y=\"1e999\" is beyond the range of a double"},
      {model(resources(tet_with("y=\"1\"", "")) + build({{3, ""}})),
       "object 3, vertex 2 has no y coordinate"},
      {model(resources(cube) + build({{7, ""}})),
       "build item 0 refers to object 7, which the model part does not define (its objects: 1): "
       "the file is corrupt; re-export it"},
      {model(resources(cube + object(2, components({{1, ""}, {5, ""}}))) + build({{2, ""}})),
       "a component of object 2 refers to object 5, which the model part does not define"},
      {model(resources(cube + object(2, components({{1, ""}, {3, ""}})) +
                       object(3, components({{2, ""}}))) +
             build({{3, ""}})),
       "the components form a cycle (objects 3 -> 2 -> 3): an object cannot contain itself"},
      {model(resources(object(4, components({{4, ""}}))) + build({{4, ""}})),
       "3D/3dmodel.model:4: the components form a cycle (objects 4 -> 4)"},
      {model(resources(cube) + "<build></build>"),
       "the <build> holds no <item>: the file places no object"},
      {model(resources(cube)), "t.3mf: 3D/3dmodel.model: the model has no <build>"},
      {model(resources(cube) + build({{1, "1 0 0 0 1 0 0 0 1 0 0"}})),
       "build item 0: transform=\"1 0 0 0 1 0 0 0 1 0 0\" has 11 numbers; a 3MF transform has 12"},
      {model(resources(cube + object(2, components({{1, "1 0 0 0 1 0 0 0 1 0 0 x"}}))) +
             build({{2, ""}})),
       "component 0 of object 2: transform=\"1 0 0 0 1 0 0 0 1 0 0 x\" 'x' is not a number"},
      {model(resources(cube + cube) + build({{1, ""}})),
       "a second object 1 (the first is on line 4); object ids are unique"},
      {model(resources("<object type=\"model\">" + cube_mesh(1) + "</object>") + build({{1, ""}})),
       "an <object> without an id"},
      {model(resources("<object id=\"1\">" + cube_mesh(1) + cube_mesh(1) + "</object>") +
             build({{1, ""}})),
       "object 1 has a second <mesh>"},
      {model(resources(cube) + "<build><item/></build>"), "build item 0 has no objectid"},
      {model(resources(cube) + build({{1, ""}})).substr(0, 300),
       "it is truncated (a damaged package?); re-export it"},
      {model(resources(object(1, "<mesh><vertices></mesh>")) + build({{1, ""}})),
       "t.3mf: 3D/3dmodel.model:4: </mesh> does not close <vertices> of line 4: the XML is "
       "malformed"},
      {"<?xml version=\"1.0\"?><!DOCTYPE model [<!ENTITY a \"aaaa\">]>" +
           model(resources(cube) + build({{1, ""}})).substr(39),
       "the part holds a DTD (<!DOCTYPE or <!ENTITY), which 3MF forbids"},
      {"<Relationships/>", "the root element is <Relationships>, not 3MF's <model>"},
      {"", "the part holds no <model> element"},
      {model(resources(cube) + "<build><item objectid=1/></build>"),
       "<item> has a malformed attribute"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.expected);
    EXPECT_HAS(error_of(package(c.model)), c.expected);
  }
}

TEST(MeshIoThreeMf, DamagedPackagesAreInputErrors) {
  const std::string m = model(resources(object(1, cube_mesh(1))) + build({{1, ""}}));
  EXPECT_HAS(error_of(""), "t.3mf: the file is empty");
  EXPECT_HAS(error_of(m), "t.3mf: not a zip archive (a .3mf file is a zip package of XML parts)");
  EXPECT_HAS(error_of(testing::make_zip(
                 {{"_rels/.rels", testing::threemf_rels()}, {"3D/other.model", m}})),
             "t.3mf: the package has no 3D model part '3D/3dmodel.model' (the part _rels/.rels "
             "names; the package holds the model part(s) 3D/other.model)");
  // A part that inflates beyond the size the directory declares; one cut short.
  auto part = testing::make_zip_part("3D/3dmodel.model", m, true);
  part.inflated_size -= 10;
  EXPECT_HAS(error_of(testing::assemble_zip(
                 {testing::make_zip_part("_rels/.rels", testing::threemf_rels(), true), part})),
             "t.3mf: the model part 3D/3dmodel.model inflates to more than the");
  part = testing::make_zip_part("3D/3dmodel.model", m, true);
  part.data.resize(part.data.size() / 2);
  EXPECT_HAS(error_of(testing::assemble_zip({part})),
             "t.3mf: the model part 3D/3dmodel.model cannot be inflated: the package is damaged");
  // Without _rels/.rels the model part is the usual one; a UTF-16 part is refused.
  EXPECT_EQ(load(testing::make_zip({{"3D/3dmodel.model", m}})).mesh.num_triangles(), 12u);
  EXPECT_HAS(error_of(testing::make_zip({{"3D/3dmodel.model", "\xFF\xFE<\0m\0"}})),
             "the part is UTF-16; 3MF model parts are UTF-8");
}

TEST(MeshIoThreeMf, InstancingIsBoundedAndNestingIsLimited) {
  // 2^31 cubes through 31 levels of two components each: refused before anything is built.
  std::string res = object(1, cube_mesh(1));
  for (int i = 2; i <= 32; ++i) {
    res += object(i, components({{i - 1, ""}, {i - 1, "1 0 0 0 1 0 0 0 1 1 0 0"}}));
  }
  const auto start = std::chrono::steady_clock::now();
  EXPECT_HAS(error_of(package(model(resources(res) + build({{32, ""}})))),
             "t.3mf: the build places 25769803776 triangles and 17179869184 vertices (every item "
             "and component instanced), more than the 21474836 triangles pickplan reads");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  // A chain of 80 objects, each a component of the next.
  std::string chain = object(1, cube_mesh(1));
  for (int i = 2; i <= 80; ++i) chain += object(i, components({{i - 1, ""}}));
  EXPECT_HAS(error_of(package(model(resources(chain) + build({{80, ""}})))),
             "components nest deeper than 64 levels");
  // 60 levels are fine.
  EXPECT_EQ(load(package(model(resources(chain) + build({{60, ""}})))).mesh.num_triangles(), 12u);
}

std::string big_model(int vertices) {
  std::string m = "<mesh><vertices>";
  for (int i = 0; i < vertices; ++i) {
    m += "<vertex x=\"" + std::to_string(i % 100) + "\" y=\"" + std::to_string(i / 100) +
         "\" z=\"0\"/>";
  }
  m += "</vertices><triangles><triangle v1=\"0\" v2=\"1\" v3=\"100\"/></triangles></mesh>";
  return package(model(resources(object(1, m)) + build({{1, ""}})));
}

TEST(MeshIoThreeMf, TheLoadBudgetAndTheCallersDeadlineStopTheRead) {
  const std::string big = big_model(140000);
  MeshLoadSettings tiny;
  tiny.timeout_s = 1e-9;
  EXPECT_HAS(error_of(big), "(no error)");
  try {
    load(big, tiny);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_HAS(e.what(), "t.3mf: reading took longer than the 1e-09 s budget");
  }
  MeshLoadSettings late;
  late.deadline = Deadline(Deadline::Clock::now() - std::chrono::seconds(1), 1e-3);
  try {
    load(big, late);
    ADD_FAILURE() << "no error";
  } catch (const BudgetExceeded& e) {
    EXPECT_HAS(e.what(), "t.3mf: the budget ran out while reading");
  }
}

TEST(MeshIoThreeMf, AssimpPathChecksThe3mfWithTheNativeReader) {
  // read_with_assimp takes the unit and the index checks from read_3mf.
  const std::string bad = package(model(
      resources(object(1, tet_mesh(1).replace(tet_mesh(1).find("v3=\"3\"/></"), 6, "v3=\"8\""))) +
      build({{1, ""}})));
  try {
    detail::read_with_assimp("", bytes_of(bad), "3mf", "t.3mf", {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_HAS(e.what(), "v3=\"8\" is beyond the object's 4 vertices");
  }
}

// --- 3DBenchy -------------------------------------------------------------------------------

TEST(MeshIoThreeMf, BenchyIsTheSameAsAssimp) {
  const fs::path benchy = testing::shared_data() / "objects/benchy/3DBenchy.3mf";
  if (!fs::exists(benchy)) {
    const char* ci = std::getenv("CI");
    if (ci != nullptr && std::string(ci) == "true")
      FAIL() << "CI=true but " << benchy << " is missing";
    GTEST_SKIP() << benchy << " not found";
  }
  std::ifstream in(benchy, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();

  auto t0 = std::chrono::steady_clock::now();
  const auto native = load_mesh(benchy);
  const double native_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t0 = std::chrono::steady_clock::now();
  const auto other = detail::read_with_assimp("", bytes_of(bytes), "3mf", benchy.string(), {});
  const double assimp_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("3DBenchy: native load %.0f ms, assimp import %.0f ms\n", native_s * 1e3,
              assimp_s * 1e3);

  // assimp reads coordinates as float: up to 1e-7 relative apart, vertex by vertex.
  const auto raw = detail::read_3mf(bytes_of(bytes), "b");
  ASSERT_EQ(raw.vertices.size(), other.vertices.size());
  ASSERT_EQ(raw.triangles, other.triangles);
  const double s = scale_of(raw.vertices);
  for (std::size_t i = 0; i < raw.vertices.size(); ++i) {
    ASSERT_LE((raw.vertices[i] - other.vertices[i]).cwiseAbs().maxCoeff(), 1e-7 * s) << i;
  }
  EXPECT_EQ(native.mesh.num_triangles(), 225154u);
  EXPECT_EQ(native.mesh.num_triangles(), other.triangles.size());
  EXPECT_EQ(native.unit_assumed, LengthUnit::kMillimetre);
  std::vector<Vec3> v = other.vertices;
  for (auto& p : v) p *= other.unit_metres;
  const TriangleMesh ref(v, other.triangles);
  // The same points merge in both (4 of them): the same vertex count once merged.
  std::vector<std::array<float, 3>> points;
  for (const auto& p : other.vertices) {
    points.push_back(
        {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  EXPECT_EQ(native.mesh.num_vertices(), points.size());
  EXPECT_EQ(native.mesh.num_vertices(), 112565u);
  EXPECT_LE((native.mesh.bounds().min - ref.bounds().min).norm(), 1e-7 * ref.bounds().diagonal());
  EXPECT_LE((native.mesh.bounds().max - ref.bounds().max).norm(), 1e-7 * ref.bounds().diagonal());
  EXPECT_NEAR(native.mesh.total_area(), ref.total_area(), 1e-6 * ref.total_area());
  const double vn = compute_mass_properties(native.mesh).volume;
  const double va = compute_mass_properties(ref).volume;
  EXPECT_NEAR(vn, va, 1e-6 * va);
  EXPECT_NEAR(vn, 1.55505e-05, 1e-9);
}

}  // namespace
}  // namespace pickplan::geometry
