// The `pickplan` CLI end to end: exit codes, JSON keys, messages.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "zip_writer.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path project() { return PICKPLAN_SOURCE_DIR; }

TEST(CliMesh, HelpAndVersion) {
  auto r = run_cli("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("mesh"), std::string::npos);
  r = run_cli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("pickplan 0."), std::string::npos);
  for (const char* sub : {"mesh info --help", "mesh repair --help", "mesh generate --help"}) {
    r = run_cli(sub);
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("Example"), std::string::npos) << sub;
  }
}

TEST(CliMesh, UsageErrorsExitTwo) {
  EXPECT_EQ(run_cli("").exit_code, 2);
  EXPECT_EQ(run_cli("mesh").exit_code, 2);
  EXPECT_EQ(run_cli("mesh info").exit_code, 2);
  EXPECT_EQ(run_cli("mesh info x.stl --bogus").exit_code, 2);
  EXPECT_EQ(run_cli("mesh info x.stl --unit parsec").exit_code, 2);
}

TEST(CliMesh, InfoOnShippedDemoPart) {
  const auto r = run_cli("mesh info " + quote(project() / "data/objects/bracket.stl") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  for (const char* key :
       {"triangles", "vertices", "watertight", "boundary_edges", "nonmanifold_edges", "components",
        "volume_m3", "center_of_mass_m", "bbox_min_m", "bbox_max_m", "unit_assumed", "issues"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_TRUE(j["watertight"].get<bool>());
  EXPECT_EQ(j["unit_assumed"], "mm");
  EXPECT_GT(j["volume_m3"].get<double>(), 0);
  EXPECT_TRUE(j["issues"].empty()) << j["issues"].dump();
}

TEST(CliMesh, GenerateInfoRepairRoundTrip) {
  ScopedTempDir t;
  const auto box = t.path / "box.stl";
  auto r = run_cli("mesh generate box " + quote(box) +
                   " --size-x 0.1 --size-y 0.2 --size-z 0.3 --unit mm");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("mesh info " + quote(box) + " --json --density 500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_NEAR(j["volume_m3"].get<double>(), 0.006, 1e-9);
  EXPECT_NEAR(j["mass_kg"].get<double>(), 3.0, 1e-6);
  EXPECT_NEAR(j["bbox_max_m"][2].get<double>(), 0.15, 1e-7);

  const auto fixed = t.path / "fixed.obj";
  r = run_cli("mesh repair " + quote(box) + " " + quote(fixed) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_TRUE(j["watertight"].get<bool>());
  EXPECT_EQ(j["output_unit"], "mm");
  EXPECT_TRUE(fs::exists(fixed));
}

TEST(CliMesh, RepairFixesInwardMeshAndReportsIt) {
  ScopedTempDir t;
  const auto p = t.path / "inward.obj";
  std::ofstream(p) << "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\n"
                      "f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n";  // every face flipped
  auto r = run_cli("mesh info " + quote(p) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_NEAR(j["volume_m3"].get<double>(), 0.001 / 6, 1e-9);  // |V|, not null
  EXPECT_GT(j["mass_kg"].get<double>(), 0);
  EXPECT_FALSE(j["solid"].get<bool>());
  EXPECT_NE(j["issues"].dump().find("inward"), std::string::npos);
  const auto out = t.path / "outward.stl";
  r = run_cli("mesh repair " + quote(p) + " " + quote(out) + " --unit m");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("triangles flipped"), std::string::npos) << r.out;
  r = run_cli("mesh info " + quote(out) + " --unit m --json");
  j = json::parse(r.out);
  EXPECT_NEAR(j["volume_m3"].get<double>(), 0.001 / 6, 1e-9);
}

TEST(CliMesh, BadFilesExitTwoWithOneLineReason) {
  ScopedTempDir t;
  const auto missing = t.path / "missing.stl";
  auto r = run_cli("mesh info " + quote(missing));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no such file"), std::string::npos);
  const auto nan = t.path / "nan.obj";
  std::ofstream(nan) << "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n";
  r = run_cli("mesh info " + quote(nan) + " --json");
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  r = run_cli("mesh info " + quote(missing) + " --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(json::parse(r.out).contains("error"));
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

// data/objects/bracket.stl is generated, not hand-made: regenerating it gives the same bytes.
TEST(CliMesh, ShippedBracketIsTheGeneratorsOutput) {
  ScopedTempDir t;
  const auto out = t.path / "bracket.stl";
  const auto r = run_cli("mesh generate bracket " + quote(out) + " --unit mm");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(slurp(out), slurp(project() / "data/objects/bracket.stl"));
}

TEST(CliMesh, ColladaUnitAndGltfLoadFromFiles) {
  ScopedTempDir t;
  const auto dae = t.path / "tri.dae";
  std::ofstream(dae) << R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
<library_geometries><geometry id="g"><mesh>
<source id="p"><float_array id="pa" count="12">0 0 0 10 0 0 0 10 0 0 0 10</float_array>
<technique_common><accessor source="#pa" count="4" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>0 2 1 0 1 3 0 3 2 1 2 3</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
  auto r = run_cli("mesh info " + quote(dae) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_EQ(j["triangles"], 4);
  EXPECT_FALSE(j["unit_guessed"].get<bool>());
  EXPECT_NEAR(j["bbox_max_m"][0].get<double>(), 0.01, 1e-9);  // 10 mm from <unit meter=0.001>
  EXPECT_TRUE(j["watertight"].get<bool>());

  const auto gltf = t.path / "tri.gltf";
  std::ofstream(gltf)
      << R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"scene":0,"nodes":[{"mesh":0,"translation":[1,0,0]}],)"
      << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
      << R"("buffers":[{"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA","byteLength":36}],)"
      << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],)"
      << R"("accessors":[{"bufferView":0,"byteOffset":0,"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0]}]})";
  r = run_cli("mesh info " + quote(gltf) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["triangles"], 1);
  EXPECT_NEAR(j["bbox_min_m"][0].get<double>(), 1.0, 1e-12);  // node translation applied
  EXPECT_FALSE(j["watertight"].get<bool>());
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

TEST(CliMesh, ThreeMfDeclaredUnitIsUsedAndReported) {
  ScopedTempDir t;
  const auto p = t.path / "tet.3mf";
  std::ofstream(p, std::ios::binary) << make_3mf_tetrahedron("unit=\"centimeter\"", 10);
  auto r = run_cli("mesh info " + quote(p) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_EQ(j["unit"], "cm");
  EXPECT_FALSE(j["unit_guessed"].get<bool>());
  EXPECT_NE(j["unit_declared"].get<std::string>().find("centimeter"), std::string::npos);
  EXPECT_FALSE(j.contains("unit_note"));
  EXPECT_NEAR(j["bbox_max_m"][0].get<double>(), 0.1, 1e-9);  // 10 cm, not 10 mm
  r = run_cli("mesh info " + quote(p));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("no unit given"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("unit        cm"), std::string::npos) << r.out;
}

TEST(CliMesh, OffCommentsBetweenRecordsKeepEveryFace) {
  ScopedTempDir t;
  const auto p = t.path / "cube_poly.off";
  std::ofstream(p) << "OFF\n# cube\n8 6 0\n# vertices\n-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n"
                      "# top\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n# faces\n4 0 3 2 1\n# comment\n"
                      "4 4 5 6 7\n4 0 1 5 4\n\n4 1 2 6 5\n# comment\n4 2 3 7 6\n4 3 0 4 7\n";
  const auto r = run_cli("mesh info " + quote(p) + " --unit m --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["triangles"], 12);
  EXPECT_TRUE(j["watertight"].get<bool>());
  EXPECT_NEAR(j["volume_m3"].get<double>(), 8.0, 1e-12);
}

TEST(CliMesh, OffFaceCountMismatchExitsTwo) {
  ScopedTempDir t;
  const auto p = t.path / "short.off";
  std::ofstream(p) << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n";
  const auto r = run_cli("mesh info " + quote(p));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("short.off"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 of 4 faces"), std::string::npos) << r.err;
}

TEST(CliMesh, OutOfRangeFaceIndexExitsTwoNamingFaceAndIndex) {
  ScopedTempDir t;
  const auto off = t.path / "bad.off";
  std::ofstream(off) << "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 77777\n";
  auto r = run_cli("mesh info " + quote(off));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.off:8: face 1 refers to vertex 77777"), std::string::npos) << r.err;
  const auto ply = t.path / "wrap.ply";
  std::ofstream(ply) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                        "property float y\nproperty float z\nelement face 1\nproperty list "
                        "uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                        "3 0 1 4294967298\n";
  r = run_cli("mesh info " + quote(ply));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("face 0 refers to vertex 4294967298"), std::string::npos) << r.err;
}

TEST(CliMesh, HugeCoordinatesAreReportedAndNotRepaired) {
  ScopedTempDir t;
  // ASCII STL is read in double precision: 1e300 stays finite (float formats make it Inf).
  const auto p = t.path / "huge.stl";
  {
    const char* v[4] = {"1e300 0 0", "1 0 0", "0 1 0", "0 0 1"};
    const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    std::ofstream o(p);
    o << "solid huge\n";
    for (const auto& t3 : f) {
      o << "facet normal 0 0 0\nouter loop\n";
      for (int k : t3) o << "vertex " << v[k] << "\n";
      o << "endloop\nendfacet\n";
    }
    o << "endsolid huge\n";
  }
  auto r = run_cli("mesh info " + quote(p) + " --unit m --json");
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  auto j = json::parse(r.out);
  EXPECT_EQ(j["out_of_range_vertices"], 1);
  EXPECT_TRUE(j["surface_area_m2"].is_null());
  EXPECT_TRUE(j["volume_m3"].is_null());
  EXPECT_NE(j["issues"].dump().find("beyond"), std::string::npos) << j["issues"].dump();
  const auto out = t.path / "fixed.stl";
  r = run_cli("mesh repair " + quote(p) + " " + quote(out));
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("huge.stl"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("beyond"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("changes: none"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliMesh, TrianglesCollapsedToOnePointAreNotWatertight) {
  ScopedTempDir t;
  const auto p = t.path / "point.stl";
  {
    std::ofstream f(p);
    f << "solid p\n";
    for (int i = 0; i < 5; ++i) {
      f << "facet normal 0 0 1\nouter loop\nvertex 1 2 3\nvertex 1 2 3\nvertex 1 2 3\n"
           "endloop\nendfacet\n";
    }
    f << "endsolid p\n";
  }
  const auto r = run_cli("mesh info " + quote(p) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_FALSE(j["watertight"].get<bool>());
  EXPECT_FALSE(j["solid"].get<bool>());
  EXPECT_EQ(j["degenerate_triangles"], 5);
  EXPECT_NE(j["issues"].dump().find("degenerate"), std::string::npos);
}

// A part whose size no hand picks is warned about in every command that loads it, naming the
// unit it was read in and the one that would fit; in JSON as `size_warning`.
TEST(CliMesh, ImplausibleSizeWarnsWithTheUnitGuess) {
  const std::string bracket = quote(project() / "data/objects/bracket.stl");
  auto r = run_cli("mesh info " + bracket + " --json");  // 40 mm: plausible
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out)["size_warning"].is_null());
  r = run_cli("mesh info " + bracket + " --unit m --json");  // millimetres read as metres
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  const std::string w = j["size_warning"].get<std::string>();
  EXPECT_NE(w.find("40 m across"), std::string::npos) << w;
  EXPECT_NE(w.find("read in m (given)"), std::string::npos) << w;
  EXPECT_NE(w.find("pass --unit mm (0.04 m across)"), std::string::npos) << w;
  EXPECT_NE(j["issues"].dump().find("40 m across"), std::string::npos) << j["issues"].dump();
  r = run_cli("mesh info " + bracket + " --unit m");
  EXPECT_NE(r.err.find("warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("40 m across"), std::string::npos) << r.err;

  const ScopedTempDir tmp;  // a 0.19 m bottle stored in metres, read as millimetres
  const auto bottle = tmp.path / "bottle.stl";
  ASSERT_EQ(
      run_cli("mesh generate cylinder " + quote(bottle) + " --radius 0.03 --height 0.19").exit_code,
      0);
  r = run_cli("mesh info " + quote(bottle) + " --unit mm --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_NE(j["size_warning"].get<std::string>().find("0.00019 m across, smaller"),
            std::string::npos)
      << j["size_warning"];
  EXPECT_NE(j["size_warning"].get<std::string>().find("pass --unit m (0.19 m across)"),
            std::string::npos)
      << j["size_warning"];

  for (const std::string& cmd :
       {"grasps plan " + bracket +
            " --unit m --hand franka_hand --planner antipodal --n 1 "
            "--budget 5 --json",
        "grasp eval " + bracket + " --unit m --hand franka_hand --pose '0 0 0 0 0 0 1' --json"}) {
    r = run_cli(cmd);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << cmd << ": " << r.err;
    j = json::parse(r.out);
    EXPECT_EQ(j["unit"], "m") << cmd;
    EXPECT_FALSE(j["unit_guessed"].get<bool>()) << cmd;
    EXPECT_NE(j["size_warning"].dump().find("40 m across"), std::string::npos) << cmd;
  }
}

// A file name longer than the file system allows is bad input that says so.
TEST(CliMesh, OverlongFileNameSaysWhy) {
  const std::string name = std::string(300, 'a') + ".stl";
  for (const std::string& cmd :
       {"mesh info " + name, "grasps plan " + name + " --hand franka_hand --planner antipodal"}) {
    const auto r = run_cli(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_NE(r.err.find("longer than the file system allows (255 bytes); rename"),
              std::string::npos)
        << r.err;
  }
}

}  // namespace
}  // namespace pickplan::testing
