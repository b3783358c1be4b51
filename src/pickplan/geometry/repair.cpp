#include "pickplan/geometry/repair.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <queue>
#include <unordered_map>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/kernels.hpp"
#include "pickplan/geometry/grid_cell.hpp"
#include "pickplan/geometry/detail/topology.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::geometry {
namespace {

// Union of vertices closer than tol; returns representative (lowest index) per vertex.
std::vector<std::uint32_t> weld(const std::vector<Vec3>& v, double tol) {
  detail::UnionFind uf(v.size());
  if (tol > 0) {
    const double inv = 1.0 / tol, tol2 = tol * tol;
    std::unordered_map<GridCell, std::vector<std::uint32_t>, GridCellHash> grid;
    grid.reserve(v.size());
    for (std::uint32_t i = 0; i < v.size(); ++i) {
      if (!v[i].allFinite()) continue;
      const GridCell c = grid_cell(v[i], inv);
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.find(c.offset(dx, dy, dz));
            if (it == grid.end()) continue;
            for (auto j : it->second) {
              if ((v[j] - v[i]).squaredNorm() < tol2) uf.unite(i, j);
            }
          }
        }
      }
      grid[c].push_back(i);
    }
  }
  std::vector<std::uint32_t> rep(v.size());
  for (std::uint32_t i = 0; i < v.size(); ++i) rep[i] = uf.find(i);
  return rep;
}

std::string count_line(std::size_t n, const std::string& what) {
  return std::to_string(n) + " " + what;
}

}  // namespace

double winding_number(const TriangleMesh& mesh, const std::vector<std::uint32_t>& faces,
                      const Vec3& p) {
  double sum = 0;
  for (auto f : faces) {
    sum += detail::triangle_solid_angle(mesh.corner(f, 0) - p, mesh.corner(f, 1) - p,
                                        mesh.corner(f, 2) - p);
  }
  return sum / (4.0 * std::numbers::pi);
}

namespace {

// The triangles whose corners are finite (the others counted as removed); InputError for a
// coordinate beyond kMaxCoordinate.
std::vector<Tri> finite_triangles(const TriangleMesh& mesh, MeshRepairResult& r) {
  const auto& V = mesh.vertices();
  std::vector<Tri> T;
  T.reserve(mesh.num_triangles());
  for (const auto& t : mesh.triangles()) {
    if (V[t[0]].allFinite() && V[t[1]].allFinite() && V[t[2]].allFinite()) {
      T.push_back(t);
    } else {
      ++r.removed_nonfinite_triangles;
    }
  }
  for (const auto& t : T) {
    for (auto i : t) {
      if (V[i].cwiseAbs().maxCoeff() > kMaxCoordinate) {
        char buf[400];
        std::snprintf(buf, sizeof(buf),
                      "vertex %u at %.3g %.3g %.3g is beyond ±%.0e m: no part is that big, and "
                      "welding, orienting and writing such coordinates gives Inf/NaN; the file "
                      "is corrupt or its unit is wrong (--unit)",
                      i, V[i].x(), V[i].y(), V[i].z(), kMaxCoordinate);
        throw InputError(buf);
      }
    }
  }
  if (r.removed_nonfinite_triangles > 0) {
    r.changes.push_back(
        count_line(r.removed_nonfinite_triangles, "triangles with NaN/Inf vertices removed"));
  }

  return T;
}

// Vertices within the weld tolerance merged; the triangles renumbered to the kept ones.
void weld_triangles(const TriangleMesh& mesh, const MeshRepairSettings& settings,
                    std::vector<Tri>& T, MeshRepairResult& r) {
  const auto& V = mesh.vertices();
  r.weld_tolerance_used =
      settings.weld_tolerance < 0 ? 1e-7 * mesh.bounds().diagonal() : settings.weld_tolerance;
  const auto rep = weld(V, r.weld_tolerance_used);
  for (std::uint32_t i = 0; i < V.size(); ++i) {
    if (rep[i] != i) ++r.welded_vertices;
  }
  for (auto& t : T) {
    for (auto& i : t) i = rep[i];
  }
  if (r.welded_vertices > 0) {
    char tol[32];
    std::snprintf(tol, sizeof(tol), "%.3g", r.weld_tolerance_used);
    r.changes.push_back(
        count_line(r.welded_vertices, std::string("vertices welded (tolerance ") + tol + " m)"));
  }

}

// Degenerate (a repeated vertex) and duplicate (the same three vertices) triangles removed.
void remove_bad_triangles(const MeshRepairSettings& settings, std::vector<Tri>& T,
                          MeshRepairResult& r) {
  {
    std::vector<Tri> kept;
    kept.reserve(T.size());
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> seen;  // hash -> kept faces
    for (const auto& t : T) {
      if (detail::index_degenerate(t)) {
        if (settings.remove_degenerate) {
          ++r.removed_degenerate;
          continue;
        }
      } else if (settings.remove_duplicates) {
        std::array<std::uint32_t, 3> k = t;
        std::sort(k.begin(), k.end());
        const std::uint64_t h = (std::uint64_t{k[0]} * 0x9e3779b97f4a7c15ULL) ^
                                (std::uint64_t{k[1]} * 0xc2b2ae3d27d4eb4fULL) ^ k[2];
        auto& bucket = seen[h];
        bool dup = false;
        for (auto j : bucket) {
          std::array<std::uint32_t, 3> q = kept[j];
          std::sort(q.begin(), q.end());
          if (q == k) {
            dup = true;
            break;
          }
        }
        if (dup) {
          ++r.removed_duplicates;
          continue;
        }
        bucket.push_back(static_cast<std::uint32_t>(kept.size()));
      }
      kept.push_back(t);
    }
    T = std::move(kept);
  }
  if (r.removed_degenerate > 0) {
    r.changes.push_back(
        count_line(r.removed_degenerate, "degenerate triangles (repeated vertex) removed"));
  }
  if (r.removed_duplicates > 0) {
    r.changes.push_back(count_line(r.removed_duplicates, "duplicate triangles removed"));
  }

}

// The vertices the triangles use, in their order; the triangles renumbered.
std::vector<Vec3> compact_vertices(const std::vector<Vec3>& V, std::vector<Tri>& T,
                                   MeshRepairResult& r) {
  std::vector<char> used(V.size(), 0);
  for (const auto& t : T) {
    for (auto i : t) used[i] = 1;
  }
  std::vector<std::uint32_t> remap(V.size(), UINT32_MAX);
  std::vector<Vec3> NV;
  NV.reserve(V.size());
  for (std::size_t i = 0; i < V.size(); ++i) {
    if (used[i]) {
      remap[i] = static_cast<std::uint32_t>(NV.size());
      NV.push_back(V[i]);
    }
  }
  for (auto& t : T) {
    for (auto& i : t) i = remap[i];
  }
  // Every vertex not in NV was either welded into another or is used by no kept face.
  r.removed_unreferenced = V.size() - NV.size() - r.welded_vertices;
  if (r.removed_unreferenced > 0) {
    r.changes.push_back(count_line(r.removed_unreferenced, "unused vertices removed"));
  }

  return NV;
}

// Orientation propagated across manifold edges: the shells (edge-connected components) and
// which triangles flip to agree with their shell's first; conflicts counted.
void propagate_orientation(const std::vector<Tri>& T, std::vector<std::vector<std::uint32_t>>& shells,
                           std::vector<char>& flip, MeshRepairResult& r) {
  const auto e = detail::sorted_half_edges(T);
  std::vector<std::vector<std::pair<std::uint32_t, bool>>> adj(T.size());
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j].key == e[i].key) ++j;
    if (j - i == 2) {
      const bool same = e[i].forward == e[i + 1].forward;
      adj[e[i].face].push_back({e[i + 1].face, same});
      adj[e[i + 1].face].push_back({e[i].face, same});
    }
    i = j;
  }
  std::vector<int> comp(T.size(), -1);
  flip.assign(T.size(), 0);
  shells.clear();
  for (std::uint32_t s = 0; s < T.size(); ++s) {
    if (comp[s] >= 0) continue;
    const int id = static_cast<int>(shells.size());
    shells.emplace_back();
    std::queue<std::uint32_t> q;
    q.push(s);
    comp[s] = id;
    while (!q.empty()) {
      const auto f = q.front();
      q.pop();
      shells[id].push_back(f);
      for (const auto& [g, same] : adj[f]) {
        const char want = static_cast<char>(flip[f] ^ (same ? 1 : 0));
        if (comp[g] < 0) {
          comp[g] = id;
          flip[g] = want;
          q.push(g);
        } else if (flip[g] != want && g > f) {
          ++r.non_orientable_edges;
        }
      }
    }
  }
}

// The propagated flips applied, then each closed shell turned outward (inward for a cavity
// nested an odd number of times).
void turn_shells_outward(const std::vector<Vec3>& NV, std::vector<Tri>& T,
                         const std::vector<std::vector<std::uint32_t>>& shells,
                         std::vector<char>& flip, MeshRepairResult& r) {
  for (std::size_t f = 0; f < T.size(); ++f) {
    if (flip[f]) std::swap(T[f][1], T[f][2]);
  }
  const TriangleMesh tmp(NV, T);
  // Sign of each shell's volume, relative to its own box centre.
  std::vector<double> vol(shells.size(), 0);
  for (std::size_t s = 0; s < shells.size(); ++s) {
    Aabb box;
    for (auto f : shells[s]) {
      for (int k = 0; k < 3; ++k) box.extend(tmp.corner(f, k));
    }
    const Vec3 ref = box.center();
    for (auto f : shells[s]) {
      vol[s] +=
          detail::signed_tet_volume(tmp.corner(f, 0), tmp.corner(f, 1), tmp.corner(f, 2), ref);
    }
  }
  // Nesting depth: how many other shells contain a point of this one (bounded work).
  std::vector<int> depth(shells.size(), 0);
  if (shells.size() > 1 && shells.size() <= 64) {
    for (std::size_t s = 0; s < shells.size(); ++s) {
      const Vec3 p = tmp.corner(shells[s][0], 0);
      for (std::size_t o = 0; o < shells.size(); ++o) {
        if (o == s) continue;
        const double w = std::abs(winding_number(tmp, shells[o], p));
        if (w > 0.5) ++depth[s];
      }
    }
  }
  std::size_t flipped_shells = 0;
  for (std::size_t s = 0; s < shells.size(); ++s) {
    const bool want_positive = depth[s] % 2 == 0;
    if ((vol[s] < 0) == want_positive) {
      ++flipped_shells;
      for (auto f : shells[s]) flip[f] ^= 1;
      for (auto f : shells[s]) std::swap(T[f][1], T[f][2]);
    }
  }
  for (std::size_t f = 0; f < T.size(); ++f) {
    if (flip[f]) ++r.flipped_triangles;
  }
  if (r.flipped_triangles > 0) {
    r.changes.push_back(count_line(r.flipped_triangles, "triangles flipped") + " (" +
                        std::to_string(flipped_shells) + " of " + std::to_string(shells.size()) +
                        " shells turned outward)");
  }
  if (r.non_orientable_edges > 0) {
    r.changes.push_back("could not orient " + std::to_string(r.non_orientable_edges) +
                        " edges: the surface is not orientable (Möbius-like)");
  }
}

}  // namespace

MeshRepairResult repair_mesh(const TriangleMesh& mesh, const MeshRepairSettings& settings) {
  MeshRepairResult r;
  std::vector<Tri> T = finite_triangles(mesh, r);
  weld_triangles(mesh, settings, T, r);
  remove_bad_triangles(settings, T, r);
  std::vector<Vec3> NV = compact_vertices(mesh.vertices(), T, r);
  // Orientation: propagate across manifold edges, then make each closed shell point
  // outward (or inward for a cavity nested an odd number of times).
  if (settings.orient && !T.empty()) {
    std::vector<std::vector<std::uint32_t>> shells;
    std::vector<char> flip;
    propagate_orientation(T, shells, flip, r);
    turn_shells_outward(NV, T, shells, flip, r);
  }

  r.mesh = TriangleMesh(std::move(NV), std::move(T));
  for (std::size_t f = 0; f < r.mesh.num_triangles(); ++f) {
    if (is_degenerate_triangle(r.mesh, f)) ++r.kept_zero_area;
  }
  if (r.kept_zero_area > 0) {
    r.changes.push_back(
        count_line(r.kept_zero_area, "zero-area triangles kept (removing them would open holes)"));
  }
  return r;
}

}  // namespace pickplan::geometry
