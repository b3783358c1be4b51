#include "pickplan/geometry/validate.hpp"

#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/kernels.hpp"
#include "pickplan/geometry/grid_cell.hpp"
#include "pickplan/geometry/detail/topology.hpp"

namespace pickplan::geometry {
namespace {

std::size_t count_near_duplicates(const std::vector<Vec3>& v, double tol) {
  if (tol <= 0 || v.empty()) return 0;
  const double inv = 1.0 / tol;
  std::unordered_map<GridCell, std::uint32_t, GridCellHash> head;
  head.reserve(v.size());
  std::vector<std::uint32_t> next(v.size(), UINT32_MAX);
  std::vector<GridCell> cell(v.size());
  for (std::uint32_t i = 0; i < v.size(); ++i) {
    if (!v[i].allFinite()) continue;
    cell[i] = grid_cell(v[i], inv);
    auto [it, inserted] = head.try_emplace(cell[i], i);
    if (!inserted) {
      next[i] = it->second;
      it->second = i;
    }
  }
  const double tol2 = tol * tol;
  std::size_t count = 0;
  for (std::uint32_t i = 0; i < v.size(); ++i) {
    if (!v[i].allFinite()) continue;
    bool dup = false;
    for (int dx = -1; dx <= 1 && !dup; ++dx) {
      for (int dy = -1; dy <= 1 && !dup; ++dy) {
        for (int dz = -1; dz <= 1 && !dup; ++dz) {
          auto it = head.find(cell[i].offset(dx, dy, dz));
          if (it == head.end()) continue;
          for (std::uint32_t j = it->second; j != UINT32_MAX; j = next[j]) {
            if (j != i && (v[j] - v[i]).squaredNorm() < tol2) {
              dup = true;
              break;
            }
          }
        }
      }
    }
    if (dup) ++count;
  }
  return count;
}

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

bool is_degenerate_triangle(const TriangleMesh& mesh, std::size_t f, double area_ratio) {
  const Tri& t = mesh.triangle(f);
  if (detail::index_degenerate(t)) return true;
  const Vec3 &a = mesh.corner(f, 0), &b = mesh.corner(f, 1), &c = mesh.corner(f, 2);
  const double l2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  if (!std::isfinite(l2)) return false;  // non-finite is reported separately
  return l2 == 0 || mesh.face_area(f) <= area_ratio * l2;
}

namespace {

// Non-finite, out-of-range and unreferenced vertices; returns the first out-of-range one.
std::size_t count_vertices(const TriangleMesh& mesh, MeshReport& r) {
  const auto& V = mesh.vertices();
  const auto& T = mesh.triangles();
  std::vector<char> used(V.size(), 0);
  for (const auto& t : T) {
    for (auto i : t) used[i] = 1;
  }
  std::size_t first_out_of_range = 0;
  for (std::size_t i = 0; i < V.size(); ++i) {
    if (!V[i].allFinite()) {
      ++r.nonfinite_vertices;
    } else if (V[i].cwiseAbs().maxCoeff() > kMaxCoordinate) {
      if (r.out_of_range_vertices++ == 0) first_out_of_range = i;
    }
    if (!used[i]) ++r.unreferenced_vertices;
  }
  r.finite = r.nonfinite_vertices == 0;
  r.in_range = r.out_of_range_vertices == 0;

  return first_out_of_range;
}

// Near-duplicate vertices, degenerate and duplicate triangles.
void count_duplicates(const TriangleMesh& mesh, const MeshValidationSettings& settings,
                      MeshReport& r) {
  const auto& V = mesh.vertices();
  const auto& T = mesh.triangles();
  const double diag = mesh.bounds().diagonal();
  r.duplicate_tolerance_used =
      settings.duplicate_tolerance < 0 ? 1e-7 * diag : settings.duplicate_tolerance;
  if (!r.in_range) r.duplicate_tolerance_used = 0;  // no grid spans such coordinates
  r.duplicate_vertices = count_near_duplicates(V, r.duplicate_tolerance_used);

  for (std::size_t f = 0; f < T.size(); ++f) {
    if (is_degenerate_triangle(mesh, f, settings.degenerate_area_ratio)) ++r.degenerate_triangles;
  }

  {  // duplicate triangles: same vertex set
    std::vector<std::array<std::uint32_t, 3>> keys;
    keys.reserve(T.size());
    for (const auto& t : T) {
      if (detail::index_degenerate(t)) continue;
      std::array<std::uint32_t, 3> k = t;
      std::sort(k.begin(), k.end());
      keys.push_back(k);
    }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < keys.size(); ++i) {
      if (keys[i] == keys[i - 1]) ++r.duplicate_triangles;
    }
  }

}

// Boundary, non-manifold and inconsistently oriented edges.
void count_edges(const std::vector<Tri>& T, MeshReport& r) {
  const auto e = detail::sorted_half_edges(T);
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j].key == e[i].key) ++j;
    const std::size_t n = j - i;
    if (n == 1) {
      ++r.boundary_edges;
    } else if (n > 2) {
      ++r.nonmanifold_edges;
    } else if (e[i].forward == e[i + 1].forward) {
      ++r.inconsistent_edges;
    }
    i = j;
  }
}

// Connected components, the signed volume and the components that face inward.
void count_components(const TriangleMesh& mesh, MeshReport& r) {
  const auto& V = mesh.vertices();
  const auto& T = mesh.triangles();
  detail::UnionFind uf(V.size());
  for (const auto& t : T) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  std::unordered_map<std::uint32_t, double> comp_volume;
  const Vec3 ref = mesh.bounds().center();
  double total = 0;
  for (std::size_t f = 0; f < T.size(); ++f) {
    const double dv =
        detail::signed_tet_volume(mesh.corner(f, 0), mesh.corner(f, 1), mesh.corner(f, 2), ref);
    comp_volume[uf.find(T[f][0])] += dv;
    total += dv;
  }
  r.components = comp_volume.size();
  const bool computable = r.finite && r.in_range;
  r.signed_volume = computable ? total : std::nan("");
  if (r.watertight && r.consistently_oriented && computable) {
    for (const auto& [root, vol] : comp_volume) {
      if (vol < 0) ++r.inward_components;
    }
  }
}

// The report's issues, in words, each with what to do about it.
void describe_issues(const TriangleMesh& mesh, std::size_t first_out_of_range, MeshReport& r) {
  const auto& V = mesh.vertices();
  const auto& T = mesh.triangles();
  auto& is = r.issues;
  if (T.empty()) is.push_back("the mesh has no triangles");
  if (r.nonfinite_vertices > 0) {
    is.push_back(plural(r.nonfinite_vertices, "vertex has", "vertices have") +
                 " NaN/Inf coordinates (corrupt file); `pickplan mesh repair` drops the "
                 "triangles that use them");
  }
  if (r.out_of_range_vertices > 0) {
    const Vec3& p = V[first_out_of_range];
    char buf[160];
    std::snprintf(buf, sizeof(buf), " (the first: vertex %zu at %.3g %.3g %.3g)",
                  first_out_of_range, p.x(), p.y(), p.z());
    char lim[32];
    std::snprintf(lim, sizeof(lim), "%.0e", kMaxCoordinate);
    is.push_back(plural(r.out_of_range_vertices, "vertex has", "vertices have") +
                 " coordinates beyond ±" + lim + " m" + buf +
                 ": out of range for any part, so area, volume and mass cannot be computed; the "
                 "file is corrupt or its unit is wrong (--unit)");
  }
  if (!T.empty() && r.degenerate_triangles == T.size()) {
    is.push_back(
        "every triangle is degenerate: the mesh has no surface (its points coincide or lie on "
        "a line)");
  }
  if (r.degenerate_triangles > 0) {
    is.push_back(plural(r.degenerate_triangles, "degenerate triangle", "degenerate triangles") +
                 " (zero area or a repeated vertex); `pickplan mesh repair` removes collapsed ones "
                 "and keeps slivers whose removal would open holes");
  }
  if (r.duplicate_triangles > 0) {
    is.push_back(plural(r.duplicate_triangles, "duplicate triangle", "duplicate triangles") +
                 " (same three vertices as another); `pickplan mesh repair` removes them");
  }
  if (r.duplicate_vertices > 0) {
    char tol[32];
    std::snprintf(tol, sizeof(tol), "%.3g", r.duplicate_tolerance_used);
    is.push_back(plural(r.duplicate_vertices, "vertex lies", "vertices lie") + " within " + tol +
                 " m of another (cracks between faces); `pickplan mesh repair` welds them");
  }
  if (r.boundary_edges > 0) {
    is.push_back(plural(r.boundary_edges, "boundary edge", "boundary edges") +
                 ": the surface has holes, it is not watertight (volume, centre of mass and "
                 "inside tests are unreliable; close the holes in a mesh editor)");
  }
  if (r.nonmanifold_edges > 0) {
    is.push_back(plural(r.nonmanifold_edges, "non-manifold edge", "non-manifold edges") +
                 " (shared by three or more triangles): overlapping or touching parts");
  }
  if (r.inconsistent_edges > 0) {
    is.push_back(plural(r.inconsistent_edges, "edge joins", "edges join") +
                 " triangles of opposite orientation; `pickplan mesh repair` orients them "
                 "consistently");
  }
  if (r.inward_components > 0) {
    is.push_back(r.inward_components == r.components
                     ? std::string("the mesh faces inward (negative volume); `pickplan mesh "
                                   "repair` flips it")
                     : plural(r.inward_components, "component faces", "components face") +
                           " inward (negative volume): an inner cavity, or flipped parts");
  }
  if (r.components > 1) {
    is.push_back(std::to_string(r.components) +
                 " separate connected components (loose parts or inner shells)");
  }
}

}  // namespace

MeshReport validate_mesh(const TriangleMesh& mesh, const MeshValidationSettings& settings) {
  MeshReport r;
  const auto& T = mesh.triangles();
  r.vertices = mesh.vertices().size();
  r.triangles = T.size();
  const auto check = [&](const char* step) {
    if (settings.deadline.expired()) {
      throw BudgetExceeded(std::string("the budget ran out checking the mesh (") + step +
                           "); give a larger budget");
    }
  };
  const std::size_t first_out_of_range = count_vertices(mesh, r);
  check("vertices");
  count_duplicates(mesh, settings, r);
  check("duplicate vertices");
  count_edges(T, r);
  check("edges");
  r.watertight =
      r.degenerate_triangles < T.size() && r.boundary_edges == 0 && r.nonmanifold_edges == 0;
  r.consistently_oriented = r.inconsistent_edges == 0;

  count_components(mesh, r);
  check("components");
  r.solid =
      r.finite && r.in_range && r.watertight && r.consistently_oriented && r.signed_volume > 0;

  describe_issues(mesh, first_out_of_range, r);
  return r;
}

}  // namespace pickplan::geometry
