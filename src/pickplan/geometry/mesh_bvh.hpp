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
#include <vector>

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
  explicit MeshBvh(const TriangleMesh& mesh);

  /// Nearest surface point within distance max_dist of p (ties: any one of them).
  /// Throws InputError for a non-finite p or a NaN/negative max_dist.
  ClosestPoint closest_point(const Vec3& p,
                             double max_dist = std::numeric_limits<double>::infinity()) const;

  /// Distance to the surface, negative inside. The sign is correct for closed, consistently
  /// outward-oriented meshes (it comes from the pseudo-normal of the closest feature).
  /// Returns +inf for an empty mesh. Throws InputError for a non-finite p.
  double signed_distance(const Vec3& p) const;
  /// signed_distance(p) < 0, for closed, consistently oriented meshes.
  bool inside(const Vec3& p) const;

  /// Generalized winding number (sum of signed solid angles / 4π, Van Oosterom–Strackee):
  /// ≈1 inside and ≈0 outside a closed outward-oriented mesh, fractional for open ones.
  /// Exact but O(number of triangles): a reference, not a fast query.
  double winding_number(const Vec3& p) const;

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

  int build(std::vector<std::uint32_t>& order, std::vector<Aabb>& boxes,
            std::vector<Vec3>& centroids, std::uint32_t begin, std::uint32_t end, int depth);
  // Closest point within squared distance max_d2; returns the slot or kNoSlot.
  std::uint32_t closest(const Vec3& p, double max_d2, ClosestPoint& out) const;
  Vec3 pseudo_normal(std::uint32_t slot, const ClosestPoint& c) const;
  static constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();

  std::vector<Node> nodes_;
  std::vector<Corners> corners_;                          // per slot, in tree order
  std::vector<std::uint32_t> tri_ids_;                    // per slot: mesh triangle index
  std::vector<Vec3> face_normals_;                        // per slot
  std::vector<std::array<Vec3, 3>> edge_normals_;         // per slot: pseudo-normal of edge k
  std::vector<std::array<std::uint32_t, 3>> vertex_ids_;  // per slot: mesh vertex indices
  std::vector<Vec3> vertex_normals_;  // per mesh vertex: angle-weighted pseudo-normal
  Aabb bounds_;
  int depth_ = 0;
  double build_seconds_ = 0;
};

}  // namespace pickplan::geometry
