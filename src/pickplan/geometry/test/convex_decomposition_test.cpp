// Convex decomposition: exactness on convex input, the volume-error bound on non-convex shapes,
// and containment (every point of the solid lies in some piece) against the winding number.
#include "pickplan/geometry/convex_decomposition.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <filesystem>
#include <fstream>
#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/primitives.hpp"

namespace pickplan::geometry {
namespace {

/// The algorithm's own result, not the disk cache's.
ConvexDecompositionSettings fresh(ConvexDecompositionSettings s = {}) {
  s.use_cache = false;
  return s;
}

/// Every hull is convex and outward wound, so a point is inside when it is behind every face.
bool inside_hull(const TriangleMesh& h, const Vec3& p) {
  for (std::size_t f = 0; f < h.num_triangles(); ++f) {
    if (h.face_normal(f).dot(p - h.corner(f, 0)) > 1e-9) return false;
  }
  return true;
}

/// The exact per-box solid volumes add up to the mesh volume, and no hull is smaller than the
/// solid it covers.
void expect_exact_volumes(const ConvexDecomposition& cd) {
  ASSERT_EQ(cd.solid_volumes.size(), cd.pieces.size());
  double sum = 0;
  for (std::size_t i = 0; i < cd.pieces.size(); ++i) {
    sum += cd.solid_volumes[i];
    EXPECT_LE(cd.solid_volumes[i], compute_mass_properties(cd.pieces[i]).volume * (1 + 1e-9))
        << "piece " << i;
  }
  EXPECT_NEAR(sum, cd.mesh_volume, 1e-9 * cd.mesh_volume);
}

/// Random points inside the solid (by the exact winding number) must lie in some piece.
void expect_contains_solid(const TriangleMesh& mesh, const ConvexDecomposition& cd, int n) {
  const MeshBvh bvh(mesh);
  Rng rng(7);
  const Aabb b = mesh.bounds();
  int tested = 0;
  for (int i = 0; i < 40 * n && tested < n; ++i) {
    const Vec3 p(rng.uniform(b.min.x(), b.max.x()), rng.uniform(b.min.y(), b.max.y()),
                 rng.uniform(b.min.z(), b.max.z()));
    if (bvh.winding_number(p) < 0.5) continue;
    ++tested;
    bool found = false;
    for (const auto& piece : cd.pieces) found = found || inside_hull(piece, p);
    EXPECT_TRUE(found) << "point " << p.transpose() << " of the solid is in no piece";
  }
  EXPECT_GT(tested, n / 2);
}

TEST(ConvexDecomposition, ConvexInputIsOnePieceWithNoError) {
  const auto box = make_box(Vec3(0.05, 0.03, 0.02));
  const auto cd = convex_decomposition(box, fresh());
  ASSERT_EQ(cd.pieces.size(), 1u);
  EXPECT_NEAR(cd.volume_error, 0.0, 1e-9);
  EXPECT_NEAR(cd.mesh_volume, 0.05 * 0.03 * 0.02, 1e-12);
}

TEST(ConvexDecomposition, LShapeSplitsExactlyIntoItsTwoBoxes) {
  // An L outline: the union of two boxes; one axis-aligned cut makes both halves convex.
  const std::vector<Eigen::Vector2d> L = {{0, 0}, {0.04, 0}, {0.04, 0.01}, {0.01, 0.01},
                                          {0.01, 0.03}, {0, 0.03}};
  const auto mesh = make_prism(L, 0.02);
  const auto cd = convex_decomposition(mesh, fresh({.max_volume_error = 0.01}));
  EXPECT_LE(cd.volume_error, 0.01);
  EXPECT_GE(cd.volume_error, -1e-9);
  EXPECT_GE(cd.pieces.size(), 2u);
  expect_contains_solid(mesh, cd, 300);
  expect_exact_volumes(cd);
}

TEST(ConvexDecomposition, TorusMeetsTheVolumeBound) {
  const auto torus = make_torus(0.04, 0.012, 32, 16);
  ConvexDecompositionSettings s = fresh();
  s.max_volume_error = 0.05;
  s.max_pieces = 48;
  const auto cd = convex_decomposition(torus, s);
  EXPECT_LE(cd.volume_error, 0.05) << cd.pieces.size() << " pieces";
  EXPECT_GE(cd.volume_error, -1e-9);
  EXPECT_FALSE(cd.budget_exhausted);
  double sum = 0;
  for (const auto& p : cd.pieces) sum += compute_mass_properties(p).volume;
  EXPECT_NEAR(sum, cd.hull_volume, 1e-9 * cd.hull_volume);
  expect_contains_solid(torus, cd, 300);
  expect_exact_volumes(cd);
}

TEST(ConvexDecomposition, DemoBracketIsWithinThreePercent) {
  const auto cd = convex_decomposition(make_demo_bracket(), fresh());
  EXPECT_LE(cd.volume_error, 0.03);
  expect_contains_solid(make_demo_bracket(), cd, 200);
}

TEST(ConvexDecomposition, RejectsOpenAndEmptyMeshes) {
  EXPECT_THROW(convex_decomposition(TriangleMesh{}), InputError);
  auto box = make_box(Vec3(1, 1, 1));
  std::vector<Tri> tris = box.triangles();
  for (auto& t : tris) std::swap(t[1], t[2]);  // inward wound: negative volume
  EXPECT_THROW(convex_decomposition(TriangleMesh(box.vertices(), tris)), InputError);
}

/// Each piece lies in its cell, and no point lies strictly inside two cells.
void expect_disjoint_cells(const TriangleMesh& mesh, const ConvexDecomposition& cd, int n) {
  ASSERT_EQ(cd.cells.size(), cd.pieces.size());
  const double tol = 1e-9 * mesh.bounds().diagonal();
  auto depth_inside = [](const std::vector<HalfSpace>& cell, const Vec3& p) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& h : cell) d = std::min(d, h.offset - h.normal.dot(p));
    return d;
  };
  for (std::size_t i = 0; i < cd.pieces.size(); ++i) {
    for (const auto& v : cd.pieces[i].vertices()) {
      EXPECT_GE(depth_inside(cd.cells[i], v), -tol) << "piece " << i << " leaves its cell";
    }
  }
  Rng rng(11);
  const Aabb b = mesh.bounds();
  for (int k = 0; k < n; ++k) {
    const Vec3 p(rng.uniform(b.min.x(), b.max.x()), rng.uniform(b.min.y(), b.max.y()),
                 rng.uniform(b.min.z(), b.max.z()));
    int in = 0;
    for (const auto& cell : cd.cells) in += depth_inside(cell, p) > tol;
    EXPECT_LE(in, 1) << "point " << p.transpose() << " is inside " << in << " cells";
  }
}

TEST(ConvexDecomposition, ObliqueLShapeSplitsAlongItsOwnFaces) {
  // The L of LShapeSplitsExactlyIntoItsTwoBoxes turned by 45° about z: an axis-aligned cut
  // leaves a corner over-filled, a cut along the inner face splits it exactly.
  const std::vector<Eigen::Vector2d> L = {{0, 0}, {0.04, 0}, {0.04, 0.01}, {0.01, 0.01},
                                          {0.01, 0.03}, {0, 0.03}};
  std::vector<Eigen::Vector2d> turned;
  const Eigen::Rotation2Dd r(0.7853981633974483);
  for (const auto& q : L) turned.push_back(r * q);
  const auto mesh = make_prism(turned, 0.02);
  ConvexDecompositionSettings two = fresh({.max_volume_error = 0, .max_pieces = 2});
  two.hard_max_pieces = 2;
  const auto cd = convex_decomposition(mesh, two);
  ASSERT_EQ(cd.pieces.size(), 2u);
  EXPECT_LE(cd.volume_error, 1e-6);
  expect_contains_solid(mesh, cd, 300);
  expect_exact_volumes(cd);
  expect_disjoint_cells(mesh, cd, 2000);
  two.oblique_cuts = false;
  const auto axis = convex_decomposition(mesh, two);
  EXPECT_GT(axis.volume_error, 0.002);  // 0.4 %: a corner left over
  for (const auto& cell : axis.cells) {
    for (const auto& h : cell) EXPECT_NEAR(h.normal.cwiseAbs().maxCoeff(), 1.0, 1e-15);
  }
}

struct Part {
  std::filesystem::path file;
  LengthUnit unit;
  double size;  ///< largest extent as used in the scenarios (m); 0: as loaded
  double bound = 0.05;  ///< volume error
};

/// The shipped bracket and the shared parts of bench/scenarios/fdm_unloading_parts.yaml, as the
/// scenario uses them. Without PICKPLAN_DECOMP_ALL=1 a sample (the bracket, the parts that need
/// oblique cuts most); 3DBenchy (225k triangles, about 30 s) only with it.
std::vector<Part> parts_to_check(bool* missing_shared) {
  const std::filesystem::path cgal = std::filesystem::path(PICKPLAN_SHARED_DATA) / "objects/cgal";
  const std::filesystem::path benchy =
      std::filesystem::path(PICKPLAN_SHARED_DATA) / "objects/benchy/3DBenchy.3mf";
  const bool all = std::getenv("PICKPLAN_DECOMP_ALL") != nullptr;
  std::vector<Part> parts = {
      {std::filesystem::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl",
       LengthUnit::kMillimetre, 0}};
  *missing_shared = !std::filesystem::exists(cgal) || (all && !std::filesystem::exists(benchy));
  if (!std::filesystem::exists(cgal)) return parts;
  const std::vector<std::string> sample = {"couplingdown", "pinion", "joint"};
  const std::vector<std::string> every = {"anchor", "couplingdown", "rotor",
                                          "pinion", "joint",        "spool"};
  for (const auto& name : all ? every : sample) {
    parts.push_back({cgal / (name + ".off"), LengthUnit::kMetre, 0.06});
  }
  if (all && std::filesystem::exists(benchy)) {
    parts.push_back({benchy, LengthUnit::kMillimetre, 0});
  }
  return parts;
}

TEST(ConvexDecomposition, ShippedAndSharedPartsAreWithinFivePercent) {
  bool missing = false;
  const auto parts = parts_to_check(&missing);
  if (missing && std::getenv("CI")) FAIL() << PICKPLAN_SHARED_DATA << " is missing";
  for (const auto& part : parts) {
    MeshLoadSettings ls;
    ls.unit = part.unit;
    auto mesh = load_mesh(part.file, ls).mesh;
    if (part.size > 0) mesh = mesh.scaled(part.size / mesh.bounds().extent().maxCoeff());
    const ConvexDecompositionSettings s = fresh({.budget_s = 0});
    const auto cd = convex_decomposition(mesh, s);
    const std::string name = part.file.stem().string();
    std::printf("%s: %zu triangles, %zu pieces, volume error %.2f %%, %.1f s\n", name.c_str(),
                mesh.num_triangles(), cd.pieces.size(), 100 * cd.volume_error, cd.time_s);
    EXPECT_LE(cd.volume_error, part.bound) << name << ": " << cd.pieces.size() << " pieces";
    EXPECT_LE(static_cast<int>(cd.pieces.size()), s.hard_max_pieces) << name;
    expect_contains_solid(mesh, cd, 100);
    expect_exact_volumes(cd);
    expect_disjoint_cells(mesh, cd, 300);
  }
  if (missing) GTEST_SKIP() << PICKPLAN_SHARED_DATA << " not present: the bracket only";
}

TEST(ConvexDecomposition, DiskCacheReturnsTheSameDecompositionAndIgnoresDamagedFiles) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("pickplan-cvx-cache-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const char* old = std::getenv("PICKPLAN_CACHE_DIR");
  const std::string saved = old ? old : "";
  ::setenv("PICKPLAN_CACHE_DIR", dir.c_str(), 1);
  const auto mesh = make_demo_bracket();
  const auto computed = convex_decomposition(mesh);
  EXPECT_FALSE(computed.from_cache);
  const auto file = dir / "convex" / (convex_decomposition_key(mesh, {}) + ".bin");
  ASSERT_TRUE(std::filesystem::exists(file));
  const auto cached = convex_decomposition(mesh);
  EXPECT_TRUE(cached.from_cache);
  ASSERT_EQ(cached.pieces.size(), computed.pieces.size());
  for (std::size_t i = 0; i < cached.pieces.size(); ++i) {
    EXPECT_EQ(cached.pieces[i].vertices(), computed.pieces[i].vertices());
    EXPECT_EQ(cached.pieces[i].triangles(), computed.pieces[i].triangles());
    ASSERT_EQ(cached.cells[i].size(), computed.cells[i].size());
    for (std::size_t k = 0; k < cached.cells[i].size(); ++k) {
      EXPECT_EQ(cached.cells[i][k].normal, computed.cells[i][k].normal);
      EXPECT_EQ(cached.cells[i][k].offset, computed.cells[i][k].offset);
    }
    EXPECT_EQ(cached.solid_volumes[i], computed.solid_volumes[i]);
  }
  EXPECT_EQ(cached.volume_error, computed.volume_error);
  EXPECT_EQ(cached.mesh_volume, computed.mesh_volume);
  // Other settings, another key.
  EXPECT_NE(convex_decomposition_key(mesh, {.max_volume_error = 0.01}),
            convex_decomposition_key(mesh, {}));
  // A damaged file (truncated, then an index out of range) is ignored and rewritten.
  const auto size = std::filesystem::file_size(file);
  std::filesystem::resize_file(file, size / 2);
  const auto again = convex_decomposition(mesh);
  EXPECT_FALSE(again.from_cache);
  EXPECT_EQ(again.pieces.size(), computed.pieces.size());
  EXPECT_EQ(std::filesystem::file_size(file), size);
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size - 4));
    const std::uint32_t bad = 0xffffffffu;
    f.write(reinterpret_cast<const char*>(&bad), sizeof(bad));
  }
  EXPECT_FALSE(convex_decomposition(mesh).from_cache);
  // A result cut short by its budget is not stored.
  const auto torus = make_torus(0.04, 0.012, 32, 16);
  ConvexDecompositionSettings quick;
  quick.budget_s = 1e-6;
  quick.max_volume_error = 0.001;
  const auto partial = convex_decomposition(torus, quick);
  EXPECT_TRUE(partial.budget_exhausted);
  EXPECT_FALSE(std::filesystem::exists(dir / "convex" / (convex_decomposition_key(torus, quick) + ".bin")));
  if (old) {
    ::setenv("PICKPLAN_CACHE_DIR", saved.c_str(), 1);
  } else {
    ::unsetenv("PICKPLAN_CACHE_DIR");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickplan::geometry
