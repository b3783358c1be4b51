// Bounded loading: the load budget for every format, the file-size limit, a 3MF zip bomb,
// side files that are devices, and the size plausibility warning.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "test_support.hpp"
#include "zip_writer.hpp"

namespace pickplan::geometry {
namespace {

namespace fs = std::filesystem;

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string error_of(const std::string& bytes, const std::string& ext,
                     const MeshLoadSettings& settings = {}) {
  try {
    load_mesh_from_memory(bytes_of(bytes), ext, settings, "t." + ext);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A binary STL of `n` facets, each the triangle (0,0,0) (1,0,0) (0,1,0).
std::string binary_stl(std::uint32_t n) {
  std::string s(84, '\0');
  std::memcpy(s.data() + 80, &n, 4);
  std::string facet(50, '\0');
  const float one = 1;
  std::memcpy(facet.data() + 24, &one, 4);  // second corner x
  std::memcpy(facet.data() + 40, &one, 4);  // third corner y
  s.reserve(84 + std::size_t{n} * 50);
  for (std::uint32_t i = 0; i < n; ++i) s += facet;
  return s;
}

TEST(LoadLimits, StlAndOffHonourTheLoadBudget) {
  MeshLoadSettings tiny;
  tiny.timeout_s = 1e-9;
  const std::string stl = binary_stl(200000);
  EXPECT_NE(error_of(stl, "stl", tiny).find("t.stl: reading took longer than the 1e-09 s budget"),
            std::string::npos)
      << error_of(stl, "stl", tiny);
  EXPECT_EQ(error_of(stl, "stl"), "");  // the automatic budget: 10 s + 10 s per MB
  std::string ascii = "solid s\n";
  for (int i = 0; i < 70000; ++i) {
    ascii +=
        "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\n";
  }
  ascii += "endsolid s\n";
  EXPECT_NE(error_of(ascii, "stl", tiny).find("budget"), std::string::npos);
  std::string off = "OFF\n70000 1 0\n";
  for (int i = 0; i < 70000; ++i) off += "0 0 0\n";
  off += "3 0 1 2\n";
  EXPECT_NE(error_of(off, "off", tiny).find("t.off: reading took longer"), std::string::npos);
  EXPECT_EQ(error_of(off, "off"), "");
}

// The caller's deadline (a command's budget) stops a read with BudgetExceeded, not
// InputError: the file is not to blame.
std::string budget_exceeded_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const BudgetExceeded& e) {
    return e.what();
  } catch (const InputError& e) {
    return std::string("InputError: ") + e.what();
  }
  return "";
}

TEST(LoadLimits, TheCallersDeadlineStopsEveryReaderWithBudgetExceeded) {
  MeshLoadSettings late;
  late.deadline = Deadline(Deadline::Clock::now() - std::chrono::seconds(1), 1e-3);  // passed
  ASSERT_TRUE(late.deadline.expired());
  const std::string stl = binary_stl(200000);
  std::string off = "OFF\n70000 1 0\n";
  for (int i = 0; i < 70000; ++i) off += "0 0 0\n";
  off += "3 0 1 2\n";
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  for (const auto& [bytes, ext] : {std::pair{stl, "stl"}, {off, "off"}, {obj, "obj"}}) {
    const auto what = budget_exceeded_of(
        [&] { load_mesh_from_memory(bytes_of(bytes), ext, late, std::string("t.") + ext); });
    EXPECT_NE(what.find(std::string("t.") + ext + ": the budget ran out while reading"),
              std::string::npos)
        << ext << ": " << what;
  }
  const testing::ScopedTempDir tmp;
  const fs::path f = tmp.path / "t.stl";
  std::ofstream(f, std::ios::binary) << binary_stl(4);
  EXPECT_NE(budget_exceeded_of([&] { load_mesh(f, late); }).find("before the file was read"),
            std::string::npos);
  // The same files load without a deadline.
  EXPECT_EQ(budget_exceeded_of([&] { load_mesh(f); }), "");
}

TEST(LoadLimits, ASlowImportIsKilledAtTheCallersDeadlineWithProgressOnTheWay) {
  // A 360,000-triangle torus as OBJ: assimp imports it in about 1 s.
  const testing::ScopedTempDir tmp;
  const fs::path slow = tmp.path / "torus.obj";
  save_mesh(make_torus(0.05, 0.02, 600, 300), slow);
  std::vector<double> calls;
  MeshLoadSettings s;
  s.progress = [&](double t) { calls.push_back(t); };
  const auto full = load_mesh(slow, s);
  EXPECT_EQ(full.mesh.num_triangles(), 360000u);
  ASSERT_GE(calls.size(), 1u) << "a " << full.load_time_s << " s load reported no progress";
  for (std::size_t i = 1; i < calls.size(); ++i) EXPECT_GT(calls[i], calls[i - 1]);
  EXPECT_GE(calls.front(), 0.25);
  EXPECT_LE(calls.back(), full.load_time_s);
  s.progress = nullptr;
  s.deadline = Deadline(0.1);
  const auto t0 = Deadline::Clock::now();
  const auto what = budget_exceeded_of([&] { load_mesh(slow, s); });
  const double took = std::chrono::duration<double>(Deadline::Clock::now() - t0).count();
  EXPECT_NE(what.find("the budget ran out while reading"), std::string::npos) << what;
#if defined(__SANITIZE_ADDRESS__)
  const double slack = 0.5;  // forking a sanitized process
#else
  const double slack = 0.1;
#endif
  EXPECT_LT(took, 0.1 + slack) << "the import was not stopped at the deadline";
}

TEST(LoadLimits, FileSizeLimitIsCheckedBeforeReading) {
  const testing::ScopedTempDir tmp;
  const fs::path f = tmp.path / "t.stl";
  std::ofstream(f, std::ios::binary) << binary_stl(4);
  MeshLoadSettings s;
  s.max_file_bytes = 100;
  try {
    load_mesh(f, s);
    FAIL() << "loaded a file over the limit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("284 bytes, larger than the 100 bytes a mesh file may"),
              std::string::npos)
        << e.what();
  }
  s.max_file_bytes = 284;
  EXPECT_EQ(load_mesh(f, s).file_triangles, 4u);
}

TEST(LoadLimits, ThreeMfZipBombIsRefusedBeforeInflating) {
  // The bomb is real: 8 MiB of it inflate to the declared size and checksum.
  const auto part = testing::make_zip_bomb_part("m", 8 << 20);
  z_stream zs{};
  ASSERT_EQ(inflateInit2(&zs, -MAX_WBITS), Z_OK);
  std::string out(part.inflated_size + 1, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(part.data.data()));
  zs.avail_in = static_cast<uInt>(part.data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(inflate(&zs, Z_FINISH), Z_STREAM_END);
  inflateEnd(&zs);
  out.resize(zs.total_out);
  EXPECT_EQ(out.size(), part.inflated_size);
  EXPECT_EQ(crc32(0L, reinterpret_cast<const Bytef*>(out.data()), static_cast<uInt>(out.size())),
            part.crc);

  const std::string bomb = testing::make_3mf_bomb(std::uint32_t{3} << 30);  // 3 GiB in 3 MiB
  EXPECT_LT(bomb.size(), std::size_t{4} << 20);
  const auto start = std::chrono::steady_clock::now();
  const std::string msg = error_of(bomb, "3mf");
  EXPECT_NE(msg.find("t.3mf: the 3MF package inflates to 3 GiB, more than the 1 GiB"),
            std::string::npos)
      << msg;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  const std::string ok = testing::make_3mf_tetrahedron("unit=\"millimeter\"", 40);
  EXPECT_EQ(error_of(ok, "3mf"), "");
}

TEST(LoadLimits, SideFilesThatAreDevicesAreNotRead) {
  const testing::ScopedTempDir tmp;
  fs::create_symlink("/dev/zero", tmp.path / "zero.bin");
  fs::create_symlink("/dev/zero", tmp.path / "zero.mtl");
  std::ofstream(tmp.path / "t.gltf")
      << R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
         R"("buffers":[{"uri":"zero.bin","byteLength":36}],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],)"
         R"("accessors":[{"bufferView":0,"byteOffset":0,"componentType":5126,"count":3,)"
         R"("type":"VEC3","max":[1,1,0],"min":[0,0,0]}]})";
  std::ofstream(tmp.path / "t.obj") << "mtllib zero.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(load_mesh(tmp.path / "t.gltf"), InputError);
  EXPECT_EQ(load_mesh(tmp.path / "t.obj").file_triangles, 1u);  // the material is optional
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
}

TEST(LoadLimits, ImplausibleSizeIsWarnedWithTheUnitThatFits) {
  const std::string tet =
      "v 0 0 0\nv 40 0 0\nv 0 30 0\nv 0 0 20\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  MeshLoadSettings m;
  m.unit = LengthUnit::kMetre;
  auto r = load_mesh_from_memory(bytes_of(tet), "obj", m, "t.obj");
  EXPECT_NE(r.size_warning.find("t.obj: the part is 40 m across, larger"), std::string::npos)
      << r.size_warning;
  EXPECT_NE(r.size_warning.find("if the file is in mm, pass --unit mm (0.04 m across)"),
            std::string::npos)
      << r.size_warning;
  r = load_mesh_from_memory(bytes_of(tet), "obj", {}, "t.obj");  // guessed: millimetres
  EXPECT_TRUE(r.unit_guessed);
  EXPECT_TRUE(r.size_warning.empty()) << r.size_warning;
  m.unit = LengthUnit::kMicron;  // 40 um
  r = load_mesh_from_memory(bytes_of(tet), "obj", m, "t.obj");
  EXPECT_NE(r.size_warning.find("smaller than any object a hand picks"), std::string::npos);
  EXPECT_NE(r.size_warning.find("read in um (given)"), std::string::npos) << r.size_warning;
  EXPECT_NE(r.size_warning.find("pass --unit mm"), std::string::npos) << r.size_warning;
}

}  // namespace
}  // namespace pickplan::geometry
