#pragma once
// Medial axis of a solid as a union of inscribed balls (shrinking-ball method, Ma, Bae & Choi
// 2012), and the local analysis the medial planners use.
//
// For each surface sample p with inward normal m, the ball tangent at p, centre p + r·m, is
// shrunk until it contains no surface point: start with r = half the chord along m (a ray cast;
// the ball's diameter along m must fit inside), then repeatedly take the surface point q closest
// to the centre (MeshBvh) and, while |c - q| < r, set r to the radius of the ball tangent at p
// through q, r = |p - q|² / (2 m·(q - p)). The result touches the surface at p and q; its
// object angle is the angle between the spokes p - c and q - c (180° for a ball inside a slab
// or a tube, small near convex edges, where the medial axis is surface detail). Samples grow
// along crease-preserving smoothed normals, and a shrink step that would leave the two spokes
// closer than a denoising angle is refused (Ma et al.'s planar denoising), so faceting and scan
// noise do not collapse the balls.
#include <cmath>
#include <cstdint>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/raycaster.hpp"

namespace pickplan::geometry {

struct MedialBall {
  Vec3 center = Vec3::Zero();
  double radius = 0;
  Vec3 touch_a = Vec3::Zero();  ///< the sample the ball was grown from
  Vec3 touch_b = Vec3::Zero();  ///< the second touching surface point
  double object_angle = 0;      ///< rad, angle between the spokes to touch_a and touch_b
};

struct MedialBallSettings {
  int samples = 500;        ///< area-weighted surface samples, one ball each
  int max_iterations = 40;  ///< shrink steps per ball
  /// rad: a shrink step (after the first) that would leave the spokes closer than this is
  /// surface noise next to the sample: the previous ball is kept. 0 = exact inscribed balls.
  double denoise_angle = 30.0 * M_PI / 180.0;
  /// Grow the balls along crease-preserving smoothed normals (30°) instead of face normals.
  bool smooth_normals = true;
  /// A surface point within (1 + touch_tolerance)·r of the centre counts as touching the
  /// ball when the object angle is measured (faceted and noisy surfaces).
  double touch_tolerance = 0.1;
  /// The mesh is an open but consistently outward-oriented surface (holes, missing faces):
  /// a ball is kept only if the surface at its second touching point faces away from the
  /// centre too (the ball lies on the inner side at both spokes) and that point is not on a
  /// boundary edge or corner (a ball resting on the rim of a hole), and its centre lies inside
  /// the surface's closure by majority of the crossing parities along the six axis directions
  /// (a ball below a missing bottom touches the inner side twice yet sits outside). Balls that
  /// grew out through a hole are so dropped (counted in `rejected`).
  bool open_surface = false;
};

struct MedialBalls {
  std::vector<MedialBall> balls;
  double sample_spacing = 0;  ///< sqrt(area / samples): typical distance between samples
  int rejected = 0;           ///< samples whose ball did not converge or was degenerate
  bool complete = true;       ///< false when the deadline cut the computation short
};

/// Inscribed balls of a closed, outward-oriented mesh (the caller checks that it is solid),
/// or of an open outward-oriented surface with `open_surface` set (see there).
/// Seeded (the surface sample); stops early at `deadline` (complete = false).
/// Throws InputError for samples < 1 or a mesh without area.
MedialBalls compute_medial_balls(const TriangleMesh& mesh, const MeshBvh& bvh,
                                 const RayCaster& rays, const MedialBallSettings& s,
                                 std::uint64_t seed, const Deadline& deadline = Deadline());

}  // namespace pickplan::geometry
