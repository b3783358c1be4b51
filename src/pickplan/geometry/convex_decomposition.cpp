#include "pickplan/geometry/convex_decomposition.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "pickplan/core/cache.hpp"
#include "pickplan/geometry/mesh_hash.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/bounding.hpp"
#include "pickplan/geometry/detail/convex_cell.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"

namespace pickplan::geometry {
namespace {

using detail::Cell;
using detail::CellPlane;
using detail::ClippedSurface;

double enclosed_volume(const TriangleMesh& m) {
  double v6 = 0;
  for (std::size_t f = 0; f < m.num_triangles(); ++f) {
    v6 += m.corner(f, 0).dot(m.corner(f, 1).cross(m.corner(f, 2)));
  }
  return v6 / 6.0;
}

/// Signed volume × 6 of the tetrahedron (p, q, r, s).
double orient(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s) {
  return (q - p).dot((r - p).cross(s - p));
}

/// Candidate cuts are evaluated on at most this many polygons of a piece (every k-th one), the
/// chosen cut on all of them.
constexpr std::size_t kProxyPolygons = 1500;
/// A piece of more than this many polygons tries the axis-aligned cuts and the planes through
/// its deepest concavity point only, unrefined.
constexpr std::size_t kFullSearchPolygons = 600;
/// Concavity depths are measured at the vertices, edge midpoints and centroids of at most this
/// many polygons of a piece (every k-th one).
constexpr std::size_t kSamplePolygons = 1000;
/// ... and at most this many of those points (every k-th one).
constexpr std::size_t kMaxSamples = 2000;
/// Concavity points per piece (the deepest ones, spread apart) and cut angles about each.
constexpr int kConcavityPoints = 6;
constexpr int kConcavityAngles = 6;
/// Face planes at reflex edges tried per piece, of at most kFaceGroups groups.
constexpr std::size_t kFacePlanes = 12;
constexpr std::size_t kFaceGroups = 64;
/// Rounds of local refinement of a piece's best cut.
constexpr int kRefineRounds = 3;
/// A piece's best cut by volume is "stuck" when it removes less than this share of its excess.
constexpr double kStuckGain = 0.1;

/// A piece: the solid inside a cell, its hull and its best cut.
struct Piece {
  Cell cell;
  ClippedSurface surface;
  TriangleMesh hull;
  double volume = 0;  ///< of the hull
  double solid = 0;   ///< of the solid in the cell
  bool has_cut = false;
  double split = 0;  ///< Σ of the halves' hull volumes along the best cut
  CellPlane cut;     ///< the best cut: one half n·x ≤ d, the other the rest
};

/// A concavity point: the surface normal there, how deep inside the hull along it and the
/// normal of the nearest hull facet.
struct Concavity {
  Vec3 p, to_hull, normal;
  double depth = 0;
};

/// Per triangle: Σ over its reflex (concave) edges of length × dihedral angle beyond flat.
std::vector<double> reflex_weights(const TriangleMesh& mesh) {
  std::unordered_map<std::uint64_t, std::uint32_t> first;  // directed edge → triangle
  first.reserve(3 * mesh.num_triangles());
  auto key = [](std::uint32_t a, std::uint32_t b) { return (std::uint64_t{a} << 32) | b; };
  for (std::uint32_t f = 0; f < mesh.num_triangles(); ++f) {
    const Tri& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) first.emplace(key(t[k], t[(k + 1) % 3]), f);
  }
  std::vector<double> w(mesh.num_triangles(), 0.0);
  for (std::uint32_t f = 0; f < mesh.num_triangles(); ++f) {
    const Tri& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) {
      const auto it = first.find(key(t[(k + 1) % 3], t[k]));  // the neighbour across the edge
      if (it == first.end() || it->second < f) continue;
      const std::uint32_t g = it->second;
      const Vec3& a = mesh.vertices()[t[k]];
      const Vec3& b = mesh.vertices()[t[(k + 1) % 3]];
      const Vec3& opposite = mesh.vertices()[t[(k + 2) % 3]];
      if (mesh.face_normal(g).dot(opposite - a) <= 0) continue;  // convex or flat
      const double angle =
          std::acos(std::clamp(mesh.face_normal(f).dot(mesh.face_normal(g)), -1.0, 1.0));
      const double weight = (b - a).norm() * angle;
      w[f] += weight, w[g] += weight;
    }
  }
  return w;
}

class Decomposer {
 public:
  Decomposer(const TriangleMesh& mesh, const ConvexDecompositionSettings& s, double scale)
      : mesh_(mesh),
        bvh_(mesh),
        s_(s),
        deadline_(s.budget_s),
        eps_(1e-11 * scale),
        jitter_(3.7e-7 * scale),
        reflex_(s.oblique_cuts ? reflex_weights(mesh) : std::vector<double>{}) {}

  bool expired() const { return deadline_.expired(); }

  /// The piece of the solid in `cell` (given its clipped surface), with its best cut.
  Piece make_piece(Cell cell, ClippedSurface surface) {
    Piece p;
    p.cell = std::move(cell);
    p.surface = std::move(surface);
    for (std::size_t i = 0; i < p.cell.vertices.size(); ++i) {
      if (p.cell.inside[i] < 0) p.cell.inside[i] = bvh_.inside(p.cell.vertices[i]) ? 1 : 0;
    }
    points_.clear();
    for (std::size_t k = 0; k < p.surface.size(); ++k) add_polygon(p.surface, k, points_);
    for (std::size_t i = 0; i < p.cell.vertices.size(); ++i) {
      if (p.cell.inside[i]) points_.push_back(p.cell.vertices[i]);
    }
    p.volume = hull_of(points_, &p.hull);
    if (p.volume <= 0) return p;
    p.solid = solid_volume(p);
    find_cut(p);
    return p;
  }

  /// The two halves of `p` along its best cut (empty cells when it does not cut the cell).
  std::array<Piece, 2> split(const Piece& p) {
    CellPlane a = p.cut;
    a.id = next_id_++;
    const CellPlane b{-a.n, -a.d, a.id};
    std::array<Piece, 2> out;
    Cell ca = detail::clip_cell(p.cell, a, eps_);
    Cell cb = detail::clip_cell(p.cell, b, eps_);
    if (ca.vertices.empty() || cb.vertices.empty()) return out;
    ClippedSurface sa, sb;
    detail::clip_surface(p.surface, a, sa);
    detail::clip_surface(p.surface, b, sb);
    out[0] = make_piece(std::move(ca), std::move(sa));
    out[1] = make_piece(std::move(cb), std::move(sb));
    return out;
  }

 private:
  static void add_polygon(const ClippedSurface& s, std::size_t k, std::vector<Vec3>& to) {
    to.insert(to.end(), s.points.begin() + s.start[k], s.points.begin() + s.start[k + 1]);
  }

  /// Volume of the convex hull of `pts` (sorted and deduplicated here); 0 when flat.
  static double hull_of(std::vector<Vec3>& pts, TriangleMesh* hull = nullptr) {
    std::sort(pts.begin(), pts.end(), [](const Vec3& a, const Vec3& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    if (pts.size() < 4) return 0;
    TriangleMesh h;
    try {
      h = convex_hull(pts);
    } catch (const InputError&) {
      return 0;  // flat: the solid only touches this cell
    }
    const double v = enclosed_volume(h);
    if (hull) *hull = std::move(h);
    return v;
  }

  /// Σ of the hull volumes of p's two halves along `cut`, from every k-th polygon when p has
  /// more than kProxyPolygons; +inf as soon as one half alone reaches `best`.
  double split_volume(const Piece& p, const CellPlane& cut, double best,
                      TriangleMesh* hull_a = nullptr, TriangleMesh* hull_b = nullptr) {
    pa_.clear(), pb_.clear();
    const ClippedSurface& s = p.surface;
    const std::size_t stride = std::max<std::size_t>(1, s.size() / kProxyPolygons);
    for (std::size_t k = 0; k < s.size(); k += stride) {
      const std::uint32_t b0 = s.start[k], m = s.start[k + 1] - b0;
      for (std::uint32_t i = 0; i < m; ++i) {
        const Vec3& a = s.points[b0 + i];
        const Vec3& b = s.points[b0 + (i + 1) % m];
        const double da = cut.n.dot(a) - cut.d, db = cut.n.dot(b) - cut.d;
        if (da <= 0) pa_.push_back(a);
        if (da >= 0) pb_.push_back(a);
        if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
          const Vec3 x = a + (da / (da - db)) * (b - a);
          pa_.push_back(x), pb_.push_back(x);
        }
      }
    }
    const Cell& c = p.cell;
    for (std::size_t i = 0; i < c.vertices.size(); ++i) {
      if (!c.inside[i]) continue;
      const double d = cut.n.dot(c.vertices[i]) - cut.d;
      if (d <= eps_) pa_.push_back(c.vertices[i]);
      if (d >= -eps_) pb_.push_back(c.vertices[i]);
    }
    c.for_each_edge([&](std::size_t i, std::size_t j, int, int) {
      const double di = cut.n.dot(c.vertices[i]) - cut.d, dj = cut.n.dot(c.vertices[j]) - cut.d;
      if (!((di < -eps_ && dj > eps_) || (di > eps_ && dj < -eps_))) return;
      const Vec3 x = c.vertices[i] + (di / (di - dj)) * (c.vertices[j] - c.vertices[i]);
      if (bvh_.inside(x)) pa_.push_back(x), pb_.push_back(x);
    });
    const double va = hull_of(pa_, hull_a);
    if (va >= best) return std::numeric_limits<double>::infinity();
    return va + hull_of(pb_, hull_b);
  }

  /// Surface points of p (polygon vertices, edge midpoints and centroids of at most
  /// kSamplePolygons polygons) with their outward normals, into samples_.
  void sample_surface(const Piece& p) {
    samples_.clear();
    const ClippedSurface& s = p.surface;
    const std::size_t stride = std::max<std::size_t>(1, s.size() / kSamplePolygons);
    for (std::size_t k = 0; k < s.size(); k += stride) {
      const std::uint32_t b0 = s.start[k], m = s.start[k + 1] - b0;
      const Vec3& normal = mesh_.face_normal(s.face[k]);
      Vec3 centroid = Vec3::Zero();
      for (std::uint32_t i = 0; i < m; ++i) {
        centroid += s.points[b0 + i];
        samples_.push_back({s.points[b0 + i], normal});
        samples_.push_back({0.5 * (s.points[b0 + i] + s.points[b0 + (i + 1) % m]), normal});
      }
      samples_.push_back({centroid / m, normal});
    }
    if (samples_.size() > kMaxSamples) {
      const std::size_t step = (samples_.size() + kMaxSamples - 1) / kMaxSamples;
      std::size_t n = 0;
      for (std::size_t i = 0; i < samples_.size(); i += step) samples_[n++] = samples_[i];
      samples_.resize(n);
    }
  }

  /// Depth of a surface point x (outward normal `normal`) in a hull (facet normals fn, offsets
  /// fd): the distance along the normal to the hull's boundary; also the nearest facet's normal.
  static double depth_in(const std::vector<Vec3>& fn, const std::vector<double>& fd, const Vec3& x,
                         const Vec3& normal, Vec3* nearest_normal = nullptr) {
    double depth = std::numeric_limits<double>::infinity();
    double nearest = depth;
    for (std::size_t f = 0; f < fn.size(); ++f) {
      const double d = fd[f] - fn[f].dot(x), along = fn[f].dot(normal);
      if (along > 1e-9) depth = std::min(depth, d / along);
      if (nearest_normal && d < nearest) nearest = d, *nearest_normal = fn[f];
    }
    return depth;
  }

  static void facets(const TriangleMesh& hull, std::vector<Vec3>& fn, std::vector<double>& fd) {
    fn.clear(), fd.clear();
    for (std::size_t f = 0; f < hull.num_triangles(); ++f) {
      fn.push_back(hull.face_normal(f));
      fd.push_back(fn.back().dot(hull.corner(f, 0)));
    }
  }

  /// The deepest point of samples_ on the side sign · (n·x − d) ≤ 0 of `cut` in `hull`.
  double max_depth(const TriangleMesh& hull, const CellPlane& cut, double sign) {
    facets(hull, fn_, fd_);
    double deepest = 0;
    for (const auto& [x, normal] : samples_) {
      if (sign * (cut.n.dot(x) - cut.d) > 0) continue;
      const double d = depth_in(fn_, fd_, x, normal);
      if (std::isfinite(d)) deepest = std::max(deepest, d);
    }
    return deepest;
  }

  /// The deepest points of p's concavities (samples_), at least a fifth of the hull's diagonal
  /// apart. Depth: the distance from a surface point along its outward normal to the hull, so
  /// that the middle of a hole's wall is deep although its vertices lie on the hull.
  std::vector<Concavity> concavities(const Piece& p) {
    facets(p.hull, fn_, fd_);
    std::vector<Concavity> all;
    for (const auto& [x, normal] : samples_) {
      Concavity c{x, Vec3::Zero(), normal, 0};
      c.depth = depth_in(fn_, fd_, x, normal, &c.to_hull);
      if (std::isfinite(c.depth)) all.push_back(c);
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const Concavity& a, const Concavity& b) { return a.depth > b.depth; });
    const double diag = p.hull.bounds().diagonal();
    std::vector<Concavity> out;
    for (const auto& c : all) {
      if (static_cast<int>(out.size()) == kConcavityPoints || c.depth < 1e-4 * diag) break;
      bool apart = true;
      for (const auto& o : out) apart = apart && (o.p - c.p).norm() >= 0.1 * diag;
      if (apart) out.push_back(c);
    }
    return out;
  }

  /// The planes of the faces at p's reflex edges, grouped (normals within 3°, offsets within
  /// 1e-3 of the hull's diagonal), the kFacePlanes heaviest groups by reflex weight.
  void add_face_planes(const Piece& p, std::size_t count) {
    struct Group {
      Vec3 n;
      double d, weight;
    };
    std::vector<Group> groups;
    const double diag = p.hull.bounds().diagonal();
    for (std::size_t k = 0; k < p.surface.size(); ++k) {
      const std::uint32_t f = p.surface.face[k];
      if (reflex_[f] <= 0) continue;
      const Vec3& n = mesh_.face_normal(f);
      const double d = n.dot(mesh_.corner(f, 0));
      bool merged = false;
      for (auto& g : groups) {
        if (g.n.dot(n) > 0.9986 && std::abs(g.d - d) < 1e-3 * diag) {
          g.weight += reflex_[f], merged = true;
          break;
        }
      }
      if (!merged && groups.size() < kFaceGroups) groups.push_back({n, d, reflex_[f]});
    }
    std::stable_sort(groups.begin(), groups.end(),
                     [](const Group& a, const Group& b) { return a.weight > b.weight; });
    for (std::size_t i = 0; i < groups.size() && i < count; ++i) {
      candidates_.push_back({groups[i].n, groups[i].d + jitter_, -1});
    }
  }

  /// p's best cut among: axis-aligned planes evenly spaced across its hull and, with oblique
  /// cuts, the planes of the faces at its reflex edges and planes through its concavity points
  /// (see below); the best one refined, and replaced when it is stuck (fewer for a piece of
  /// more than kFullSearchPolygons polygons).
  void find_cut(Piece& p) {
    const int per_axis = s_.cuts_per_axis;
    const bool large = p.surface.size() > kFullSearchPolygons;
    candidates_.clear();
    const Aabb span = p.hull.bounds();
    for (int axis = 0; axis < 3; ++axis) {
      for (int i = 1; i <= per_axis; ++i) {
        const double at = span.min[axis] +
                          (span.max[axis] - span.min[axis]) * i / static_cast<double>(per_axis + 1);
        candidates_.push_back({Vec3::Unit(axis), at + jitter_, -1});
      }
    }
    const std::size_t first_oblique = candidates_.size();
    if (s_.oblique_cuts) {
      add_face_planes(p, large ? 0 : kFacePlanes);
      sample_surface(p);
      const std::vector<Concavity> deep = concavities(p);
      for (std::size_t i = 0; i < deep.size() && i < (large ? 1u : deep.size()); ++i) {
        const Concavity& c = deep[i];
        // Planes holding the surface normal at kConcavityAngles angles about it, from the one
        // parallel to the nearest hull facet (a quarter turn on: the plane through a hole's or
        // a gear's axis, across the hole or the tooth gap), and the plane across the normal (a
        // tooth's root off the hub).
        Vec3 u = c.to_hull - c.to_hull.dot(c.normal) * c.normal;
        if (u.norm() < 0.1) {
          int least = 0;
          c.normal.cwiseAbs().minCoeff(&least);
          u = c.normal.cross(Vec3::Unit(least));
        }
        u.normalize();
        const Vec3 v = c.normal.cross(u);
        for (int k = 0; k < kConcavityAngles; ++k) {
          const double t = std::numbers::pi * k / kConcavityAngles;
          const Vec3 n = (std::cos(t) * u + std::sin(t) * v).normalized();
          candidates_.push_back({n, n.dot(c.p) + jitter_, -1});
        }
        candidates_.push_back({c.normal, c.normal.dot(c.p) + jitter_, -1});
      }
    }
    double best = std::numeric_limits<double>::infinity();
    for (const auto& cut : candidates_) {
      if (expired()) break;
      const double v = split_volume(p, cut, best);
      if (v < best) best = v, p.cut = cut, p.has_cut = true;
    }
    if (!p.has_cut) return;
    if (s_.oblique_cuts) refine(p, best, large ? 0 : kRefineRounds);
    p.split = best;
    // A cut that gains little by volume (a hole or a gear's gaps cut in half still fill both
    // hulls) is replaced by the oblique cut that leaves the shallowest concavity in its halves.
    if (p.volume - best >= kStuckGain * (p.volume - p.solid)) return;
    double shallowest = max_split_depth(p, p.cut);
    for (std::size_t i = first_oblique; i < candidates_.size() && !expired(); ++i) {
      const double d = max_split_depth(p, candidates_[i]);
      if (d < shallowest) shallowest = d, p.cut = candidates_[i];
    }
  }

  /// Hill-climbs p's cut: offsets by ± a step along its normal and tilts by ± an angle about
  /// two axes in the plane (about the point of the plane nearest the hull's centre), halving
  /// both steps each round.
  void refine(Piece& p, double& best, int rounds) {
    const Aabb span = p.hull.bounds();
    double step = 0.03 * span.diagonal(), angle = 0.06;
    for (int round = 0; round < rounds && !expired(); ++round, step *= 0.5, angle *= 0.5) {
      const CellPlane c = p.cut;
      const Vec3 at = span.center() - (c.n.dot(span.center()) - c.d) * c.n;
      int least = 0;
      c.n.cwiseAbs().minCoeff(&least);
      const Vec3 u = c.n.cross(Vec3::Unit(least)).normalized(), v = c.n.cross(u);
      CellPlane tries[6];
      for (int k = 0; k < 2; ++k) {
        const double sign = k ? -1.0 : 1.0;
        tries[k] = {c.n, c.d + sign * step, -1};
        for (int a = 0; a < 2; ++a) {
          const Vec3 n =
              (std::cos(angle) * c.n + sign * std::sin(angle) * (a ? v : u)).normalized();
          tries[2 + 2 * a + k] = {n, n.dot(at), -1};
        }
      }
      for (const auto& t : tries) {
        const double vol = split_volume(p, t, best);
        if (vol < best) best = vol, p.cut = t;
      }
    }
  }

  /// The deeper of the deepest concavities of p's halves along `cut`.
  double max_split_depth(const Piece& p, const CellPlane& cut) {
    TriangleMesh ha, hb;
    split_volume(p, cut, std::numeric_limits<double>::infinity(), &ha, &hb);
    return std::max(max_depth(ha, cut, 1.0), max_depth(hb, cut, -1.0));
  }

  /// Length of the segment u → v inside the solid: the signed sum over its crossings with the
  /// surface (1-D divergence theorem) plus the whole length when v is inside. A crossing through
  /// a mesh edge counts once (an edge of zero orientation belongs to the triangle that has it
  /// from its lower to its higher vertex index).
  double inside_length(const Vec3& u, const Vec3& v) const {
    Aabb box;
    box.min = u.cwiseMin(v), box.max = u.cwiseMax(v);
    const double len = (v - u).norm();
    double sum = 0;
    bvh_.for_each_overlap(box, [&](std::uint32_t f) {
      const Tri& t = mesh_.triangle(f);
      const Vec3* q[3] = {&mesh_.vertices()[t[0]], &mesh_.vertices()[t[1]],
                          &mesh_.vertices()[t[2]]};
      const double su = orient(*q[0], *q[1], *q[2], u), sv = orient(*q[0], *q[1], *q[2], v);
      if ((su < 0) == (sv < 0)) return;
      bool side[3];
      for (int e = 0; e < 3; ++e) {
        const int i = e, j = (e + 1) % 3;
        const double w = orient(u, v, *q[i], *q[j]);
        side[e] = w == 0 ? t[i] < t[j] : w > 0;
      }
      if (side[0] != side[1] || side[1] != side[2]) return;
      sum += (sv > su ? 1.0 : -1.0) * (su / (su - sv)) * len;
    });
    if (bvh_.inside(v)) sum += len;
    return sum;
  }

  /// Exact volume of the solid inside p's cell, by the divergence theorem with the field
  /// (x − c) / 3, c a cell vertex: the clipped surface contributes its tetrahedra with apex c,
  /// and each facet f (n·x = d) not through c contributes (d − n·c) / 3 × the area of the
  /// solid's cross-section inside the facet. That area follows the same way in 2-D (field
  /// (y − c_f) / 2, c_f a facet vertex): the surface's cut segments on the facet (the clipped
  /// polygons' edges on its plane, normal the surface normal projected into the plane) and the
  /// facet's edges, each with its length inside the solid.
  double solid_volume(const Piece& p) const {
    const Cell& cell = p.cell;
    const ClippedSurface& s = p.surface;
    const Vec3 c = cell.vertices[0];
    double v6 = 0;
    for (std::size_t k = 0; k < s.size(); ++k) {
      const std::uint32_t b0 = s.start[k], m = s.start[k + 1] - b0;
      for (std::uint32_t i = 1; i + 1 < m; ++i) {
        v6 += orient(c, s.points[b0], s.points[b0 + i], s.points[b0 + i + 1]);
      }
    }
    const std::size_t nf = cell.planes.size();
    std::vector<double> weight(nf), area(nf, 0.0);
    std::vector<Vec3> origin(nf, c);
    for (std::size_t f = 0; f < nf; ++f) {
      const CellPlane& pl = cell.planes[f];
      const auto& on0 = cell.on[0];
      weight[f] = std::find(on0.begin(), on0.end(), pl.id) != on0.end() ? 0.0 : pl.d - pl.n.dot(c);
      for (std::size_t i = 0; i < cell.vertices.size(); ++i) {
        const auto& on = cell.on[i];
        if (std::find(on.begin(), on.end(), pl.id) != on.end()) {
          origin[f] = cell.vertices[i];
          break;
        }
      }
    }
    for (std::size_t k = 0; k < s.size(); ++k) {
      const std::uint32_t b0 = s.start[k], m = s.start[k + 1] - b0;
      const Vec3& nt = mesh_.face_normal(s.face[k]);
      for (std::uint32_t i = 0; i < m; ++i) {
        const std::uint32_t ia = b0 + i, ib = b0 + (i + 1) % m;
        for (int id : detail::common_tags(s.tags[ia], s.tags[ib])) {
          const int f = id < 0 ? -1 : cell.plane_index(id);
          if (f < 0 || weight[f] == 0) continue;
          const Vec3& n = cell.planes[f].n;
          const Vec3 mv = nt - nt.dot(n) * n;
          const double mn = mv.norm();
          if (mn < 1e-12) continue;
          const Vec3& a = s.points[ia];
          const Vec3& b = s.points[ib];
          area[f] += 0.5 * (b - a).norm() * (0.5 * (a + b) - origin[f]).dot(mv) / mn;
        }
      }
    }
    cell.for_each_edge([&](std::size_t i, std::size_t j, int ida, int idb) {
      const int fa = cell.plane_index(ida), fb = cell.plane_index(idb);
      if (weight[fa] == 0 && weight[fb] == 0) return;
      const double len = inside_length(cell.vertices[i], cell.vertices[j]);
      if (len == 0) return;
      for (const auto& [f, g] : {std::pair{fa, fb}, std::pair{fb, fa}}) {
        if (weight[f] == 0) continue;
        const Vec3& n = cell.planes[f].n;
        const Vec3& ng = cell.planes[g].n;
        const Vec3 mv = (ng - ng.dot(n) * n).normalized();
        area[f] += 0.5 * len * (cell.vertices[i] - origin[f]).dot(mv);
      }
    });
    double volume = v6 / 6.0;
    for (std::size_t f = 0; f < nf; ++f) volume += weight[f] * area[f] / 3.0;
    return volume;
  }

  const TriangleMesh& mesh_;
  MeshBvh bvh_;
  ConvexDecompositionSettings s_;
  Deadline deadline_;
  double eps_;     ///< cell vertices this close to a cutting plane lie on it
  double jitter_;  ///< offset of every candidate plane, off round coordinates and mesh vertices
  int next_id_ = 6;
  std::vector<Vec3> points_, pa_, pb_;
  std::vector<double> reflex_;  ///< per triangle, reflex_weights
  std::vector<CellPlane> candidates_;
  std::vector<std::pair<Vec3, Vec3>> samples_;  ///< surface points and normals of one piece
  std::vector<Vec3> fn_;                        ///< hull facet normals
  std::vector<double> fd_;                      ///< hull facet offsets
};

ConvexDecomposition compute(const TriangleMesh& mesh, const ConvexDecompositionSettings& settings) {
  Stopwatch clock;
  if (mesh.empty()) throw InputError("convex_decomposition: the mesh has no triangles");
  if (!mesh.all_finite()) {
    throw InputError(
        "convex_decomposition: the mesh has non-finite coordinates; repair it first "
        "(pickplan mesh repair)");
  }
  if (settings.max_pieces < 1 || settings.cuts_per_axis < 1 || !(settings.max_volume_error >= 0) ||
      !(settings.acceptable_volume_error >= 0)) {
    throw InputError(
        "convex_decomposition: max_pieces and cuts_per_axis must be ≥ 1 and "
        "max_volume_error and acceptable_volume_error ≥ 0");
  }
  ConvexDecomposition out;
  out.mesh_volume = enclosed_volume(mesh);
  if (!(out.mesh_volume > 0)) {
    throw InputError(
        "convex_decomposition: the mesh encloses no positive volume (it is open or wound "
        "inward); close and orient it first (pickplan mesh repair)");
  }
  Aabb root = mesh.bounds();
  const double scale = std::max(root.diagonal(), 1e-300);
  const Vec3 pad = Vec3::Constant(1e-9 * std::max(1.0, scale));
  root.min -= pad;
  root.max += pad;
  Decomposer dec(mesh, settings, scale);
  std::vector<Piece> pieces;
  pieces.push_back(dec.make_piece(detail::box_cell(root), detail::whole_surface(mesh)));
  double total = pieces[0].volume;
  const double allowed = out.mesh_volume * (1.0 + settings.max_volume_error);
  const double acceptable = out.mesh_volume * (1.0 + settings.acceptable_volume_error);
  auto more = [&] {
    const int n = static_cast<int>(pieces.size());
    return n < settings.max_pieces || (total > acceptable && n < settings.hard_max_pieces);
  };
  while (total > allowed && more()) {
    if (dec.expired()) {
      out.budget_exhausted = true;
      break;
    }
    // Cut the piece whose best cut gains the most, counting a tenth of a piece's excess as the
    // least it gains (a cut may gain nothing by itself: a ring cut in half still has the hole
    // in both hulls; the next cuts remove it).
    auto priority = [](const Piece& p) {
      if (!p.has_cut) return -1.0;
      return std::max(p.volume - p.split, kStuckGain * (p.volume - p.solid));
    };
    auto it = std::max_element(pieces.begin(), pieces.end(), [&](const Piece& a, const Piece& b) {
      return priority(a) < priority(b);
    });
    if (priority(*it) <= 1e-9 * out.mesh_volume) break;
    auto halves = dec.split(*it);
    if (halves[0].cell.vertices.empty()) {
      it->has_cut = false;
      continue;
    }
    total -= it->volume;
    pieces.erase(it);
    for (auto& h : halves) {
      if (h.volume <= 0) continue;
      total += h.volume;
      pieces.push_back(std::move(h));
    }
  }
  if (dec.expired()) out.budget_exhausted = true;
  out.hull_volume = 0;
  for (auto& p : pieces) {
    if (p.volume <= 0) continue;
    out.hull_volume += p.volume;
    out.solid_volumes.push_back(p.solid);
    std::vector<HalfSpace> cell;
    for (const auto& pl : p.cell.planes) cell.push_back({pl.n, pl.d});
    out.cells.push_back(std::move(cell));
    out.pieces.push_back(std::move(p.hull));
  }
  out.volume_error = out.hull_volume / out.mesh_volume - 1.0;
  out.time_s = clock.seconds();
  return out;
}

constexpr std::string_view kMagic("PPCVXD01", 8);
constexpr std::uint64_t kFormat = 2;  // bump when the file layout or the method changes

void write_vec3(cache::Writer& w, const Vec3& v) { w.pod(v.x()), w.pod(v.y()), w.pod(v.z()); }
Vec3 read_vec3(cache::Reader& r) {
  double x = 0, y = 0, z = 0;
  r.pod(x), r.pod(y), r.pod(z);
  return {x, y, z};
}

std::string serialize(const ConvexDecomposition& d) {
  cache::Writer w;
  w.pod(kFormat);
  w.pod(d.mesh_volume), w.pod(d.hull_volume), w.pod(d.volume_error);
  w.vec(d.solid_volumes);
  w.pod(static_cast<std::uint64_t>(d.pieces.size()));
  for (std::size_t i = 0; i < d.pieces.size(); ++i) {
    w.pod(static_cast<std::uint64_t>(d.cells[i].size()));
    for (const auto& h : d.cells[i]) write_vec3(w, h.normal), w.pod(h.offset);
    w.pod(static_cast<std::uint64_t>(d.pieces[i].num_vertices()));
    for (const auto& v : d.pieces[i].vertices()) write_vec3(w, v);
    w.vec(d.pieces[i].triangles());
  }
  return std::move(w.out);
}

std::optional<ConvexDecomposition> deserialize(std::string_view bytes) {
  cache::Reader r{bytes};
  std::uint64_t format = 0;
  r.pod(format);
  if (!r.ok || format != kFormat) return std::nullopt;
  ConvexDecomposition d;
  r.pod(d.mesh_volume), r.pod(d.hull_volume), r.pod(d.volume_error);
  r.vec(d.solid_volumes);
  const std::uint64_t n = r.count(24);
  if (!r.ok || n != d.solid_volumes.size()) return std::nullopt;
  for (std::uint64_t i = 0; i < n && r.ok; ++i) {
    std::vector<HalfSpace> cell(r.count(32));
    for (auto& h : cell) h.normal = read_vec3(r), r.pod(h.offset);
    std::vector<Vec3> vertices(r.count(24));
    for (auto& v : vertices) v = read_vec3(r);
    std::vector<Tri> triangles;
    r.vec(triangles);
    if (!r.ok) return std::nullopt;
    for (const auto& t : triangles) {
      for (auto k : t) {
        if (k >= vertices.size()) return std::nullopt;
      }
    }
    d.cells.push_back(std::move(cell));
    d.pieces.emplace_back(std::move(vertices), std::move(triangles));
    if (!d.pieces.back().all_finite()) return std::nullopt;
  }
  if (!r.done()) return std::nullopt;
  return d;
}

}  // namespace

std::string convex_decomposition_key(const TriangleMesh& mesh,
                                     const ConvexDecompositionSettings& settings) {
  cache::Hasher h;
  h.pod(kFormat);
  hash_mesh(h, mesh);
  h.pod(settings.max_volume_error), h.pod(settings.max_pieces), h.pod(settings.cuts_per_axis);
  h.pod(settings.oblique_cuts);
  h.pod(settings.acceptable_volume_error), h.pod(settings.hard_max_pieces);
  return h.hex();
}

ConvexDecomposition convex_decomposition(const TriangleMesh& mesh,
                                         const ConvexDecompositionSettings& settings) {
  Stopwatch clock;
  std::filesystem::path file;
  if (settings.use_cache && !mesh.empty()) {
    const auto dir = cache::cache_dir();
    if (!dir.empty()) {
      file = dir / "convex" / (convex_decomposition_key(mesh, settings) + ".bin");
      if (auto bytes = cache::read_file(file, kMagic)) {
        if (auto d = deserialize(*bytes)) {
          d->from_cache = true;
          d->time_s = clock.seconds();
          return std::move(*d);
        }
      }
    }
  }
  ConvexDecomposition out = compute(mesh, settings);
  if (!file.empty() && !out.budget_exhausted) cache::write_file(file, kMagic, serialize(out));
  return out;
}

}  // namespace pickplan::geometry
