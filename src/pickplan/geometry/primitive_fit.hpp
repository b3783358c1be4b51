#pragma once
// Shape primitives fitted to a surface: boxes, cylinders, spheres and cones (frusta), and a
// recursive decomposition of a mesh into such primitives (the input of the `primitives` grasp
// planner, after Miller, Knoop, Christensen & Allen, "Automatic grasp planning using shape
// primitives", ICRA 2003, who modelled objects by hand; here the model is fitted).
//
// Everything works on a seeded, area-weighted surface sample (points with face normals), so
// open or non-manifold meshes are fine. Fits:
//   - sphere: algebraic least squares (|p|² + D·p + G = 0);
//   - cylinder: for each candidate axis (the principal axes of the points and the eigenvectors
//     of the normals' scatter matrix Σ n nᵀ), refined to the direction of least variance of the
//     side normals (a cylinder's side normals are perpendicular to its axis, a cone's make one
//     angle with it), a least-squares circle of the side samples (|n·axis| < 0.3) projected onto
//     the plane normal to the axis, the height from the samples' extent along it; best axis kept;
//   - cone: the cylinder's axis candidates, radius a linear function of height (least squares
//     over the non-cap samples), a frustum with radii r0 (bottom) and r1 (top);
//   - box: candidate frames (the principal axes, the normals' eigenvectors, the dominant
//     face-normal frame of the whole object; each turned about its axes in 15° steps), extents
//     from the samples; least volume.
// A round fit whose samples lie on one side of its centre or axis (the mean unit direction from
// it to the samples longer than 0.75: a shallow arc or cap, i.e. a curved sheet) is rejected.
// The kind of a part is the fit with the least mean |distance of the samples to its surface|
// (a cone only below cone_gain × the cylinder's). Fit error of a primitive: that mean distance
// divided by half the primitive's smallest dimension, the farthest a point inside it can be from
// its surface (dimensionless; 0 = exact).
//
// Decomposition: fit the whole sample; while a part's error exceeds max_error (and depth, count
// and size allow), try planes normal to the part's box axes and its longest principal axis at
// evenly spaced positions (then refined around the best one), score each split by the
// children's mean absolute distance, and split when that is below split_gain × the part's.
// A split whose child's normals point mostly one way along the cut axis (mean component > 0.5:
// one face sliced off with its skin, a "peel") is not considered.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/sampling.hpp"

namespace pickplan::geometry {

enum class PrimitiveKind : std::uint8_t { kBox, kCylinder, kSphere, kCone };
const char* to_string(PrimitiveKind k);

/// A fitted primitive. Frame: `center` and unit axes (columns of `axes`, right-handed).
///   box:      full side lengths along the axes = (size.x, size.y, size.z);
///   cylinder: axis = axes.col(2), radius = size.x (= size.y), height = size.z;
///   sphere:   radius = size.x (= size.y = size.z), axes arbitrary;
///   cone:     frustum along axes.col(2), radius r0 = size.x at z = -height/2, r1 = size.y at
///             z = +height/2, height = size.z.
struct FittedPrimitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  Vec3 center = Vec3::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Vec3 size = Vec3::Zero();
  double fit_error = 0;      ///< mean |distance| / half the smallest dimension (header)
  double mean_distance = 0;  ///< m, mean |distance| of the samples to the surface
  double area = 0;           ///< m², surface area the part's samples stand for
  int samples = 0;           ///< samples in the part
  int depth = 0;             ///< splits from the whole object to this part
  /// Share of each face covered by the part's samples (sample area near the face / face area;
  /// decompose_into_primitives fills it, the single fits leave 1). Box: faces +x, -x, +y, -y,
  /// +z, -z of its axes; cylinder and cone: [4] the +z cap, [5] the -z cap; a face cut open by
  /// a split (or missing in the mesh) is near 0.
  std::array<double, 6> cover = {1, 1, 1, 1, 1, 1};

  Vec3 axis() const { return axes.col(2); }
  /// Unsigned distance from p to the primitive's surface.
  double distance(const Vec3& p) const;
};

struct PrimitiveFitSettings {
  int samples = 800;         ///< surface samples of the whole object (≥ 16)
  double max_error = 0.04;   ///< a part with a larger fit error is split (if allowed)
  int max_depth = 3;         ///< splits along one branch at most
  int max_primitives = 8;    ///< parts in the result at most (≥ 1)
  double min_part_size = 0;  ///< m: no split leaves a child whose largest extent is smaller
  double split_gain = 0.6;   ///< split only when the children's mean distance is below this ×
  int split_planes = 8;      ///< coarse plane positions per axis (then 2 refinements)
  double min_split_fraction = 0.05;  ///< each child keeps at least this share of the samples
  bool cones = true;                 ///< fit cones (frusta) as well
  double cone_gain = 0.7;            ///< a cone replaces the cylinder only below this × its error
};

struct PrimitiveDecomposition {
  std::vector<FittedPrimitive> primitives;  ///< largest area first
  FittedPrimitive whole;  ///< the fit of the whole object (the only part when splits = 0)
  int samples = 0;        ///< surface samples used
  int splits = 0;         ///< accepted splits
  bool complete = true;   ///< false when the deadline stopped the refinement
};

/// Fits of one kind to a set of samples (at least 4; fewer or degenerate input gives a
/// primitive with fit_error = +inf). `frames` adds candidate box frames (columns = axes).
FittedPrimitive fit_sphere(std::span<const SurfaceSample> s);
FittedPrimitive fit_cylinder(std::span<const SurfaceSample> s);
FittedPrimitive fit_cone(std::span<const SurfaceSample> s);
FittedPrimitive fit_box(std::span<const SurfaceSample> s,
                        std::span<const Eigen::Matrix3d> frames = {});
/// The best of the four kinds (cones only with settings.cones).
FittedPrimitive fit_best(std::span<const SurfaceSample> s, const PrimitiveFitSettings& settings,
                         std::span<const Eigen::Matrix3d> frames = {});

/// The dominant face-normal frame of a sample: the normal direction (±) carrying the most area
/// (within 5°), then the most area among the normals perpendicular to it. Falls back to the
/// principal axes of the points when no perpendicular normals exist (a sphere).
Eigen::Matrix3d dominant_normal_frame(std::span<const SurfaceSample> s);

/// Decomposes the mesh into primitives (seeded sample; stops refining at `deadline`).
/// Throws InputError for a mesh without area or with all vertices in one point, and for
/// settings out of range (samples < 16, max_primitives < 1, negative sizes, NaN).
PrimitiveDecomposition decompose_into_primitives(const TriangleMesh& mesh,
                                                 const PrimitiveFitSettings& settings,
                                                 std::uint64_t seed,
                                                 const Deadline& deadline = Deadline());

}  // namespace pickplan::geometry
