#pragma once
// A rectangle swept through a mesh along its normal: the exact first touch, and what touches
// within a tolerance of it. The one implementation of the query behind the parallel-jaw pads'
// closing, the articulated hands' box links on approach and the medial planners' jaw
// pre-checks (hand/closing.cpp, grasp/medial_jaw.cpp).
//
// In the orthonormal frame (u, v, w) at `origin`, the rectangle u0 ≤ u ≤ u1, v0 ≤ v ≤ v1 moves
// along +w from w_min to w_max. Each triangle the prism [u0, u1] × [v0, v1] × [w_min, w_max]
// overlaps is clipped to it (exact: Sutherland–Hodgman on its five planes, in (u, v, w)
// coordinates); the first touch is the lowest w of a clipped polygon. The traversal is
// nearest-first over the BVH with the cutoff at the first touch (plus the tolerance), and the
// BVH's planar patches (flat faces of CAD parts) wholly inside the prism are taken whole: w is
// linear over them, so the extremes over their hull's corners are those over all their
// vertices. A patch taken while the first touch was still further away may end beyond the
// final tolerance: then the sweep restarts triangle by triangle (the visitor's restart()).
// Allocation-free; the visitor keeps what it needs.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "pickplan/geometry/mesh_bvh.hpp"

namespace pickplan::geometry {

struct RectangleSweep {
  Vec3 origin = Vec3::Zero();
  Vec3 u = Vec3::UnitX(), v = Vec3::UnitY(), w = Vec3::UnitZ();  ///< orthonormal
  double u0 = 0, u1 = 0, v0 = 0, v1 = 0;  ///< the rectangle, in (u, v)
  double w_min = 0;                       ///< the prism's back
  double w_max = 0;                       ///< the farthest travel of interest
  /// Collect: hand the visitor every polygon and patch reaching within `tolerance` of the
  /// lowest w so far (false: only the first touch is computed, the visitor is not called).
  bool collect = false;
  double tolerance = 0;
  bool use_patches = true;
  /// |normal · w| a planar patch needs to be taken whole (below: triangle by triangle).
  double patch_min_facing = 0;
  /// What lies behind w_min: clipped away (kClip), or a triangle reaching behind it is
  /// skipped whole (kSkip: only what lies wholly in front of the back plane counts).
  enum class Behind { kClip, kSkip } behind = Behind::kClip;
};

/// A clipped triangle handed to the visitor.
struct SweptPolygon {
  std::uint32_t face = 0;                     ///< mesh face index
  const Vec3* corners = nullptr;              ///< the triangle's corners (the BVH's copies)
  const Vec3* normal = nullptr;               ///< its outward unit normal (the BVH's copy)
  const std::uint32_t* vertex_ids = nullptr;  ///< its mesh vertices
  const Vec3* local = nullptr;                ///< the clipped polygon in (u, v, w)
  const Vec3* world = nullptr;                ///< the same in the mesh's frame
  int n = 0;                                  ///< its vertex count (3 to 8)
  bool clipped = false;  ///< false: local[i] is corners[i], vertex_ids apply
  double w_lo = 0;       ///< lowest w of the polygon
  double best = 0;       ///< the first touch so far, this polygon included
};

/// Sweeps q.u × q.v through the BVH's mesh along q.w. Returns the first touch's w, +inf when
/// nothing lies in the prism. With q.collect the visitor is called as
///   restart()                          the sweep starts again without patches: drop all
///   patch(PlanarPatch, w_lo, w_hi)     a planar patch taken whole (hull corners' w range)
///   polygon(SweptPolygon)              a clipped triangle with w_lo ≤ first touch + tol
/// in traversal order; what lies beyond the final first touch + tolerance is the visitor's to
/// filter (the cutoff only falls).
/// Hot kernel (bench_closing, bench_grasps): every parallel-jaw closing and every medial jaw
/// pre-check runs it per pad; one traversal with its clip state local, allocation-free.
template <class Visitor>
double sweep_rectangle(const MeshBvh& bvh, const RectangleSweep& q, Visitor&& visitor) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const Vec3 &o = q.origin, &U = q.u, &V = q.v, &W = q.w;
  const double tol = q.collect ? q.tolerance : 0.0;
  // The object's own extent along W bounds the culling box (w_min may lie far behind it),
  // with slack: a corner can lie exactly at that extent.
  double w_box = q.w_min;
  {
    const Aabb& ob = bvh.bounds();
    if (ob.empty()) return inf;
    const Vec3 mid = 0.5 * (ob.min + ob.max) - o, half = 0.5 * (ob.max - ob.min);
    w_box = std::max(q.w_min, mid.dot(W) - half.dot(W.cwiseAbs()) - 1e-6 * (1 + half.norm()));
    if (w_box > q.w_max) return inf;
  }
  Aabb box;
  for (int c = 0; c < 8; ++c)
    box.extend(o + ((c & 1) ? q.u1 : q.u0) * U + ((c & 2) ? q.v1 : q.v0) * V +
               ((c & 4) ? q.w_max : w_box) * W);
  const Vec3 Ua = U.cwiseAbs(), Va = V.cwiseAbs(), Wa = W.cwiseAbs();
  // Lower bound of w over a node; +inf for one outside the prism's rectangle or behind its
  // back (by more than 1 nm, far above rounding: its triangles all fail the clipping).
  auto bound = [&](const Vec3& lo, const Vec3& hi) {
    constexpr double slack = 1e-9;
    const Vec3 mid = 0.5 * (lo + hi) - o, half = 0.5 * (hi - lo);
    const double cu = mid.dot(U), ru = half.dot(Ua), cv = mid.dot(V), rv = half.dot(Va);
    const double cw = mid.dot(W), rw = half.dot(Wa);
    if (cu + ru < q.u0 - slack || cu - ru > q.u1 + slack || cv + rv < q.v0 - slack ||
        cv - rv > q.v1 + slack || cw + rw < q.w_min - slack)
      return inf;
    return cw - rw;
  };
  const bool skip_behind = q.behind == RectangleSweep::Behind::kSkip;
  // The triangle P clipped to the prism's sides (and, with kClip, its back) into poly, in
  // (u, v, w), and into world, in the mesh's frame (cut points interpolated there too, so they
  // lie on the triangle's edges as exactly as its corners); returns the vertex count (0: it
  // misses) and whether any corner was cut.
  auto clip = [&](const Vec3* P, Vec3* poly, Vec3* world, bool& clipped) {
    Vec3 next[9], next_world[9];
    int inside = 0b11111, outside = 0b11111;  // half spaces all corners keep / all drop
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = P[k] - o;
      poly[k] = Vec3(d.dot(U), d.dot(V), d.dot(W));
      const int keep = (poly[k].x() >= q.u0) | (poly[k].x() <= q.u1) << 1 |
                       (poly[k].y() >= q.v0) << 2 | (poly[k].y() <= q.v1) << 3 |
                       (skip_behind || poly[k].z() >= q.w_min) << 4;
      inside &= keep;
      outside &= ~keep;
    }
    clipped = false;
    for (int k = 0; k < 3; ++k) world[k] = P[k];
    // Fast paths (most triangles of a dense mesh): wholly inside, or wholly outside one side.
    if (inside == 0b11111) return 3;
    if (outside != 0) return 0;
    clipped = true;
    // Keep a·p ≥ b for the half spaces u ≥ u0, -u ≥ -u1, v ≥ v0, -v ≥ -v1, w ≥ w_min.
    const double sgn[5] = {1, -1, 1, -1, 1}, lim[5] = {q.u0, -q.u1, q.v0, -q.v1, q.w_min};
    int n = 3;
    for (int e = 0; e < (skip_behind ? 4 : 5) && n > 0; ++e) {
      const int ax = e / 2;
      int m = 0;
      for (int i = 0; i < n; ++i) {
        const Vec3& A = poly[i];
        const Vec3& B = poly[(i + 1) % n];
        const double da = sgn[e] * A[ax] - lim[e], db = sgn[e] * B[ax] - lim[e];
        if (da >= 0) next_world[m] = world[i], next[m++] = A;
        if ((da >= 0) != (db >= 0)) {
          const double t = da / (da - db);
          next_world[m] = world[i] + t * (world[(i + 1) % n] - world[i]);
          next[m++] = A + t * (B - A);
        }
      }
      n = m;
      for (int i = 0; i < n; ++i) poly[i] = next[i], world[i] = next_world[i];
    }
    return n;
  };
  // The lowest w in [w_min, w_max] so far; `none` above w_max: nothing found yet.
  const double none = std::nextafter(q.w_max, inf);
  double best = none;
  double patch_w_hi = -inf;
  auto take = [&](const MeshBvh::PlanarPatch& pp, double& cutoff, bool use_patches) {
    constexpr double m = 1e-9;  // wholly inside: 1 nm clear of the prism's sides and back
    if (!use_patches || !(std::abs(pp.normal.dot(W)) >= q.patch_min_facing)) return false;
    const Vec3 mid = 0.5 * (pp.lo + pp.hi) - o, half = 0.5 * (pp.hi - pp.lo);
    const double cu = mid.dot(U), ru = half.dot(Ua), cv = mid.dot(V), rv = half.dot(Va);
    const double cw = mid.dot(W), rw = half.dot(Wa);
    if (!(cu - ru > q.u0 + m && cu + ru < q.u1 - m && cv - rv > q.v0 + m && cv + rv < q.v1 - m &&
          cw - rw > q.w_min + m))
      return false;
    double lo = inf, hi = -inf;
    for (std::uint32_t i = 0; i < pp.hull_size; ++i) {
      const double x = (pp.hull[i] - o).dot(W);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    if (!q.collect) {
      if (lo < best) best = lo;
      cutoff = best;
      return true;
    }
    if (lo > best + tol) {  // no triangle of it reaches within the tolerance
      cutoff = best + tol;
      return true;
    }
    if (hi > std::min(best, lo) + tol) return false;  // straddles: triangle by triangle
    if (lo < best) best = lo;
    patch_w_hi = std::max(patch_w_hi, hi);
    visitor.patch(pp, lo, hi);
    cutoff = best + tol;
    return true;
  };
  auto pass = [&](bool use_patches) {
    best = none;
    patch_w_hi = -inf;
    bvh.for_each_overlap_ordered_planar(
        box, bound,
        [&](const MeshBvh::PlanarPatch& pp, double& cutoff) {
          return take(pp, cutoff, use_patches);
        },
        [&](std::uint32_t f, const Vec3* P, const Vec3& fn, const std::uint32_t* vid) -> double {
          Vec3 poly[9], world[9];
          bool clipped = false;
          const int n = clip(P, poly, world, clipped);
          double w = inf;
          for (int i = 0; i < n; ++i) w = std::min(w, poly[i].z());
          // Clipped at the back, a polygon lies in front of it (up to rounding).
          const bool in_front = n > 0 && (!skip_behind || w >= q.w_min);
          if (in_front && w < best) best = w;
          if (!q.collect) return best;
          if (in_front && w <= best + tol) {
            visitor.polygon(SweptPolygon{f, P, &fn, vid, poly, world, n, clipped, w, best});
          }
          return best + tol;
        });
  };
  pass(q.use_patches);
  if (q.collect && best < none && patch_w_hi > best + tol) {
    visitor.restart();
    pass(false);
  }
  return best < none ? best : inf;
}

/// A visitor for sweeps that need only the first touch.
struct NoSweepVisitor {
  void restart() {}
  void patch(const MeshBvh::PlanarPatch&, double, double) {}
  void polygon(const SweptPolygon&) {}
};

}  // namespace pickplan::geometry
