#pragma once
// MeshBvh: double-precision bounding volume hierarchy over a TriangleMesh for proximity queries:
// closest point, signed distance and inside tests (angle-weighted pseudo-normals, Bærentzen &
// Aanæs 2005), and an exact generalized winding number as an O(n) reference.
//
// The hierarchy is a flat array of axis-aligned boxes built with a binned surface-area
// heuristic; leaves hold at most 4 triangles. Queries are const, allocation-free (fixed-size
// traversal stack) and safe to call from several threads at once. Triangles with a non-finite
// corner are left out; zero-area triangles are kept (their closest points lie on their edges).
// The BVH copies what it needs, so the mesh may be destroyed after construction.
#include <array>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

/// Which part of a triangle a closest point lies on.
enum class TriangleFeature : std::uint8_t {
  kFace,    ///< the interior
  kEdge,    ///< edge `index`, from corner index to corner (index + 1) % 3
  kVertex,  ///< corner `index`
};

/// Closest point on one triangle: the point, the feature it lies on and its barycentric
/// coordinates (weights of corners 0, 1, 2; they sum to 1).
struct TrianglePoint {
  Vec3 point = Vec3::Zero();
  Vec3 barycentric = Vec3(1, 0, 0);
  TriangleFeature feature = TriangleFeature::kVertex;
  std::uint8_t index = 0;
};

/// Closest point to `p` on triangle (a, b, c), by Voronoi regions (Ericson, Real-Time Collision
/// Detection, 5.1.5). Zero-area triangles are handled (closest point on their edges).
TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

/// Result of MeshBvh::closest_point. When `found` is false, nothing lay within max_dist.
struct ClosestPoint {
  static constexpr std::uint32_t kNoTriangle = std::numeric_limits<std::uint32_t>::max();

  bool found = false;
  Vec3 point = Vec3::Zero();
  double distance = std::numeric_limits<double>::infinity();
  std::uint32_t triangle = kNoTriangle;  ///< index into mesh.triangles()
  TriangleFeature feature = TriangleFeature::kFace;
  std::uint8_t feature_index = 0;  ///< edge or corner number (0..2) for kEdge / kVertex
  Vec3 barycentric = Vec3(1, 0, 0);
};

class MeshBvh {
 public:
  /// An empty BVH: every query finds nothing.
  MeshBvh() = default;
  /// Throws BudgetExceeded when `stop` has passed after one of the build's steps (planar
  /// components, tree, normals).
  explicit MeshBvh(const TriangleMesh& mesh, const Deadline& stop = Deadline());

  /// Nearest surface point within distance max_dist of p (ties: any one of them).
  /// Throws InputError for a non-finite p or a NaN/negative max_dist.
  ClosestPoint closest_point(const Vec3& p,
                             double max_dist = std::numeric_limits<double>::infinity()) const;

  /// Distance to the surface, negative inside. The sign is correct for closed, consistently
  /// outward-oriented meshes (it comes from the pseudo-normal of the closest feature).
  /// Returns +inf for an empty mesh. Throws InputError for a non-finite p.
  double signed_distance(const Vec3& p) const;
  /// signed_distance(p) < 0, for closed, consistently oriented meshes; false outside the
  /// mesh's bounding box (for any mesh: an open one's sign is arbitrary far from it).
  bool inside(const Vec3& p) const;

  /// Generalized winding number (sum of signed solid angles / 4π, Van Oosterom–Strackee):
  /// ≈1 inside and ≈0 outside a closed outward-oriented mesh, fractional for open ones.
  /// Exact but O(number of triangles): a reference, not a fast query.
  double winding_number(const Vec3& p) const;

  /// Calls f(triangle) with the mesh index of every triangle whose bounding box overlaps
  /// `box` (each once). If f returns bool, returning false stops the search. Allocation-free.
  template <class F>
  void for_each_overlap(const Aabb& box, F&& f) const {
    traverse([&box](const Node& n) { return node_overlaps(n, box); },
             [&](std::uint32_t slot) {
               return !triangle_overlaps(slot, box) || call(f, tri_ids_[slot]);
             });
  }

  /// Calls f(triangle) for the triangles of every leaf whose box passes test(lo, hi) (and
  /// whose ancestors did): a custom culling shape (e.g. an oriented box). If f returns false
  /// the search stops. Allocation-free.
  template <class Test, class F>
  void for_each_in(Test&& test, F&& f) const {
    traverse(
        [&test](const Node& n) {
          return test(Vec3(n.lo[0], n.lo[1], n.lo[2]), Vec3(n.hi[0], n.hi[1], n.hi[2]));
        },
        [&](std::uint32_t slot) { return call(f, tri_ids_[slot]); });
  }

  /// Like for_each_overlap, but nearest-first along a direction: bound(lo, hi) gives a lower
  /// bound of the caller's key over a box, f(triangle) processes a triangle and returns the
  /// current cutoff; subtrees (children visited smaller bound first) whose bound exceeds the
  /// cutoff are skipped, and so are those whose bound is +inf (a box that holds nothing of
  /// interest, e.g. outside a swept prism). Used for first-contact searches. Allocation-free.
  template <class Bound, class F>
  void for_each_overlap_ordered(const Aabb& box, Bound&& bound, F&& f) const {
    ordered(box, bound, [&](std::uint32_t s) { return f(tri_ids_[s]); });
  }

  /// for_each_overlap_ordered with f(triangle, corners, normal): the triangle's three corners
  /// (as in the mesh, corner order kept) and unit normal come from the tree's own copies, which
  /// lie in traversal order (no indirect lookups into the mesh). Same visits, same order.
  template <class Bound, class F>
  void for_each_overlap_ordered_corners(const Aabb& box, Bound&& bound, F&& f) const {
    ordered(box, bound, [&](std::uint32_t s) {
      return f(tri_ids_[s], static_cast<const Vec3*>(corners_[s].p), face_normals_[s]);
    });
  }
  /// for_each_overlap_ordered_corners with f(triangle, corners, normal, vertex_ids): also the
  /// mesh vertex index of each corner (< num_mesh_vertices()), e.g. to take a vertex shared
  /// by several visited triangles once. Same visits, same order.
  template <class Bound, class F>
  void for_each_overlap_ordered_vertices(const Aabb& box, Bound&& bound, F&& f) const {
    ordered(box, bound, [&](std::uint32_t s) {
      return f(tri_ids_[s], static_cast<const Vec3*>(corners_[s].p), face_normals_[s],
               vertex_ids_[s].data());
    });
  }
  /// A triangle's bounding sphere about its centroid: centre (a + b + c) / 3, radius the
  /// largest corner distance from it (a cheap lower bound of distances to the triangle).
  struct CentroidSphere {
    Vec3 centre;
    double radius;
  };
  /// for_each_overlap_ordered_corners with f(triangle, corners, normal, sphere). Same visits.
  template <class Bound, class F>
  void for_each_overlap_ordered_spheres(const Aabb& box, Bound&& bound, F&& f) const {
    ordered(box, bound, [&](std::uint32_t s) {
      return f(tri_ids_[s], static_cast<const Vec3*>(corners_[s].p), face_normals_[s], spheres_[s]);
    });
  }

  /// Vertices of the mesh the tree was built from (the range of vertex indices).
  std::size_t num_mesh_vertices() const { return vertex_normals_.size(); }

  /// A subtree of at least kMinPatchTriangles triangles that all lie in one plane with one
  /// outward normal (within 1e-6 rad and 1e-9 of the mesh's size): a flat face of a CAD part.
  /// Its vertices' convex hull stands for all of them in queries that need only extremes of
  /// linear functions (the first touch of a plane swept along a direction, the touching
  /// region's extent and hull).
  struct PlanarPatch {
    Vec3 normal;                          ///< unit: the triangles' (area-weighted) mean normal
    const Vec3* stable_normal = nullptr;  ///< the tree's copy of `normal` (lives with it)
    Vec3 normal_sum;                      ///< sum of the triangles' unit normals
    Vec3 area_normal;                     ///< sum of area × unit normal over the triangles
    Vec3 lo, hi;                          ///< the subtree's box
    std::uint32_t triangles = 0;
    const Vec3* hull = nullptr;  ///< convex hull of the vertices, counter-clockwise about normal
    const std::uint32_t* hull_ids = nullptr;  ///< their mesh vertex indices
    /// per hull vertex: how many of the patch's triangles have it as a corner
    const std::uint32_t* hull_corners = nullptr;
    std::uint32_t hull_size = 0;
  };
  static constexpr std::uint32_t kMinPatchTriangles = 16;
  std::size_t num_planar_patches() const { return patches_.size(); }

  /// for_each_overlap_ordered_vertices, where a subtree that is a planar patch is first
  /// offered whole: patch(const PlanarPatch&, double& cutoff) returns true when it took the
  /// patch (and may lower or raise the cutoff), false to visit its triangles as usual.
  template <class Bound, class Patch, class F>
  void for_each_overlap_ordered_planar(const Aabb& box, Bound&& bound, Patch&& patch, F&& f) const {
    ordered(
        box, bound,
        [&](std::uint32_t s) {
          return f(tri_ids_[s], static_cast<const Vec3*>(corners_[s].p), face_normals_[s],
                   vertex_ids_[s].data());
        },
        [&](std::uint32_t node, double& cutoff) {
          const std::uint32_t k = patch_of_node_.empty() ? kNoPatch : patch_of_node_[node];
          if (k == kNoPatch) return false;
          const PatchData& d = patches_[k];
          const Node& n = nodes_[node];
          PlanarPatch view;
          view.normal = d.normal;
          view.stable_normal = &d.normal;
          view.normal_sum = d.normal_sum;
          view.area_normal = d.area_normal;
          view.lo = Vec3(n.lo[0], n.lo[1], n.lo[2]);
          view.hi = Vec3(n.hi[0], n.hi[1], n.hi[2]);
          view.triangles = d.triangles;
          view.hull = patch_hull_.data() + d.hull_first;
          view.hull_ids = patch_hull_ids_.data() + d.hull_first;
          view.hull_corners = patch_hull_corners_.data() + d.hull_first;
          view.hull_size = d.hull_size;
          return static_cast<bool>(patch(static_cast<const PlanarPatch&>(view), cutoff));
        });
  }

  bool empty() const { return nodes_.empty(); }
  std::size_t num_triangles() const { return tri_ids_.size(); }  ///< triangles in the tree
  std::size_t num_nodes() const { return nodes_.size(); }
  int depth() const { return depth_; }
  const Aabb& bounds() const { return bounds_; }
  double build_seconds() const { return build_seconds_; }

  /// Traversal stack size; the builder keeps the tree shallower than this.
  static constexpr int kMaxDepth = 96;

 private:
  struct Node {
    double lo[3];
    double hi[3];
    std::uint32_t first;  // leaf: first slot in the triangle arrays; inner: right child
    std::uint32_t count;  // leaf: number of triangles (1..4); inner: 0 (left child = next)
  };
  struct Corners {
    Vec3 p[3];
  };
  // Does the bounding box of the triangle in `slot` overlap `box`?
  bool triangle_overlaps(std::uint32_t slot, const Aabb& box) const {
    const Corners& c = corners_[slot];
    const Vec3 lo = c.p[0].cwiseMin(c.p[1]).cwiseMin(c.p[2]);
    const Vec3 hi = c.p[0].cwiseMax(c.p[1]).cwiseMax(c.p[2]);
    return (lo.array() <= box.max.array()).all() && (hi.array() >= box.min.array()).all();
  }
  // Nearest-first traversal (see for_each_overlap_ordered); f(slot) returns the cutoff;
  // take(node, cutoff) may take a whole subtree instead of visiting it.
  struct NoTake {
    bool operator()(std::uint32_t, double&) const { return false; }
  };
  template <class Bound, class F, class Take = NoTake>
  void ordered(const Aabb& box, Bound&& bound, F&& f, Take&& take = Take{}) const {
    if (nodes_.empty()) return;
    std::uint32_t stack[2 * kMaxDepth + 2];
    double keys[2 * kMaxDepth + 2];
    int top = 0;
    double cutoff = std::numeric_limits<double>::infinity();
    auto overlaps = [&box](const Node& n) { return node_overlaps(n, box); };
    auto node_bound = [&](const Node& n) {
      return bound(Vec3(n.lo[0], n.lo[1], n.lo[2]), Vec3(n.hi[0], n.hi[1], n.hi[2]));
    };
    if (!overlaps(nodes_[0])) return;
    stack[top] = 0;
    keys[top++] = node_bound(nodes_[0]);
    while (top > 0) {
      --top;
      const std::uint32_t ni = stack[top];
      if (keys[top] > cutoff || keys[top] == std::numeric_limits<double>::infinity()) continue;
      const Node& n = nodes_[ni];
      if constexpr (!std::is_same_v<std::decay_t<Take>, NoTake>) {
        if (take(ni, cutoff)) continue;
      }
      if (n.count > 0) {
        // A leaf inside the box holds only triangles whose boxes lie inside it too.
        const bool inside = n.lo[0] >= box.min.x() && n.hi[0] <= box.max.x() &&
                            n.lo[1] >= box.min.y() && n.hi[1] <= box.max.y() &&
                            n.lo[2] >= box.min.z() && n.hi[2] <= box.max.z();
        for (std::uint32_t s = n.first; s < n.first + n.count; ++s) {
          if (inside || triangle_overlaps(s, box)) {
            cutoff = f(s);
          }
        }
        continue;
      }
      const std::uint32_t a = ni + 1, b = n.first;
      const bool oa = overlaps(nodes_[a]), ob = overlaps(nodes_[b]);
      const double ka = oa ? node_bound(nodes_[a]) : 0, kb = ob ? node_bound(nodes_[b]) : 0;
      // Push the farther child first so the nearer one is processed next.
      if (oa && ob) {
        if (ka <= kb) {
          stack[top] = b, keys[top++] = kb;
          stack[top] = a, keys[top++] = ka;
        } else {
          stack[top] = a, keys[top++] = ka;
          stack[top] = b, keys[top++] = kb;
        }
      } else if (oa) {
        stack[top] = a, keys[top++] = ka;
      } else if (ob) {
        stack[top] = b, keys[top++] = kb;
      }
    }
  }

  // f(triangle) → continue? (void callbacks always continue)
  template <class F>
  static bool call(F& f, std::uint32_t tri) {
    if constexpr (std::is_same_v<decltype(f(tri)), bool>) {
      return f(tri);
    } else {
      f(tri);
      return true;
    }
  }
  // Depth-first over the nodes passing test(node); leaf(slot) → continue?
  template <class Test, class Leaf>
  void traverse(Test&& test, Leaf&& leaf) const {
    if (nodes_.empty()) return;
    std::uint32_t stack[2 * kMaxDepth + 2];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const std::uint32_t ni = stack[--top];
      const Node& n = nodes_[ni];
      if (!test(n)) continue;
      if (n.count > 0) {
        for (std::uint32_t s = n.first; s < n.first + n.count; ++s) {
          if (!leaf(s)) return;
        }
      } else {
        stack[top++] = n.first;  // right child
        stack[top++] = ni + 1;   // left child
      }
    }
  }
  static bool node_overlaps(const Node& n, const Aabb& box) {
    return !(n.lo[0] > box.max.x() || n.hi[0] < box.min.x() || n.lo[1] > box.max.y() ||
             n.hi[1] < box.min.y() || n.lo[2] > box.max.z() || n.hi[2] < box.min.z());
  }

  // centroids: the split keys (a planar component's triangles share its centroid, so that
  // the component stays together until a range holds it alone; then `own`, each triangle's
  // centroid, takes over); component: per triangle, its planar component or kNoPatch.
  int build(std::vector<std::uint32_t>& order, std::vector<Aabb>& boxes,
            std::vector<Vec3>& centroids, const std::vector<Vec3>& own,
            const std::vector<std::uint32_t>& component, std::uint32_t begin, std::uint32_t end,
            int depth);
  // Per finite triangle (the others are left out of `order`): its box and centroid.
  static void triangle_boxes(const TriangleMesh& mesh, std::vector<std::uint32_t>& order,
                             std::vector<Aabb>& boxes, std::vector<Vec3>& centroids);
  // Planar components: triangles joined across shared edges when they lie in one plane with
  // one normal; per triangle its component (kNoPatch below kMinPatchTriangles triangles), and
  // the split key of a component's triangles set to the component's centroid.
  std::vector<std::uint32_t> planar_components(const TriangleMesh& mesh,
                                               const std::vector<std::uint32_t>& order,
                                               const std::vector<Aabb>& boxes,
                                               std::vector<Vec3>& centroids) const;
  // During construction: throws BudgetExceeded every 4096th `i` once the build's deadline
  // has passed (stop_ is set only while the constructor runs).
  void poll(std::size_t i, const char* step) const;
  const Deadline* stop_ = nullptr;
  // Triangle data in tree order (corners, ids, face normals, centroid spheres).
  void store_triangles(const TriangleMesh& mesh, const std::vector<std::uint32_t>& order);
  // Angle-weighted vertex pseudo-normals.
  void build_vertex_normals(std::size_t num_vertices);
  // Edge pseudo-normals: the (equally weighted) normals of all faces sharing the edge.
  void build_edge_normals();
  // Closest point within squared distance max_d2; returns the slot or kNoSlot.
  std::uint32_t closest(const Vec3& p, double max_d2, ClosestPoint& out) const;
  Vec3 pseudo_normal(std::uint32_t slot, const ClosestPoint& c) const;
  static constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();

  std::vector<Node> nodes_;
  std::vector<Corners> corners_;                          // per slot, in tree order
  std::vector<std::uint32_t> tri_ids_;                    // per slot: mesh triangle index
  std::vector<Vec3> face_normals_;                        // per slot
  std::vector<CentroidSphere> spheres_;                   // per slot
  std::vector<std::array<Vec3, 3>> edge_normals_;         // per slot: pseudo-normal of edge k
  std::vector<std::array<std::uint32_t, 3>> vertex_ids_;  // per slot: mesh vertex indices
  std::vector<Vec3> vertex_normals_;  // per mesh vertex: angle-weighted pseudo-normal
  // Planar patches (subtrees of >= kMinPatchTriangles coplanar triangles).
  void build_planar_patches();
  struct PatchData {
    Vec3 normal, normal_sum, area_normal;
    std::uint32_t triangles, hull_first, hull_size;
  };
  static constexpr std::uint32_t kNoPatch = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> patch_of_node_;  // per node: index into patches_ or kNoPatch
  std::vector<PatchData> patches_;
  std::vector<Vec3> patch_hull_;
  std::vector<std::uint32_t> patch_hull_ids_;
  std::vector<std::uint32_t> patch_hull_corners_;
  Aabb bounds_;
  int depth_ = 0;
  double build_seconds_ = 0;
};

}  // namespace pickplan::geometry
