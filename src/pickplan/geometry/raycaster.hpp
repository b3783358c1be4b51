#pragma once
// RayCaster: fast ray queries against a TriangleMesh, backed by Embree 3.
//
// Embree traverses in single precision; once it has found the hit triangle, the hit distance and
// point are recomputed in double precision against that triangle's plane (the same t as a
// double Möller–Trumbore test, from 32 bytes of per-triangle data instead of 72), so `t` is
// accurate to double rounding rather than float rounding. The barycentrics u, v are Embree's
// (float precision, ~1e-7).
//
// Triangles with non-finite corners, zero area, or coordinates that overflow float are left
// out of the scene (counted in num_skipped()). The caster copies what it needs, so the mesh
// may be destroyed after construction. All queries are const, allocation-free and safe to call
// from several threads at once.
#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

/// A ray: the points origin + t·dir for t in [tmin, tmax]. `dir` need not be unit length;
/// t is measured in multiples of |dir|.
struct Ray {
  Vec3 origin = Vec3::Zero();
  Vec3 dir = Vec3::UnitZ();
  double tmin = 0;
  double tmax = std::numeric_limits<double>::infinity();
};

/// The nearest hit of a ray. When `hit` is false the other fields are unspecified
/// (t = +inf, triangle = kNoTriangle).
struct RayHit {
  static constexpr std::uint32_t kNoTriangle = std::numeric_limits<std::uint32_t>::max();

  bool hit = false;
  double t = std::numeric_limits<double>::infinity();  ///< ray parameter of the hit
  std::uint32_t triangle = kNoTriangle;                ///< index into mesh.triangles()
  Vec3 point = Vec3::Zero();                           ///< origin + t·dir
  Vec3 normal = Vec3::Zero();  ///< the mesh's face normal of `triangle` (unit, outward)
  double u = 0;                ///< barycentric weight of corner 1 (float precision)
  double v = 0;                ///< barycentric weight of corner 2 (corner 0: 1 - u - v)
};

class RayCaster {
 public:
  /// Builds the Embree scene (RTC_BUILD_QUALITY_HIGH, robust mode, one build thread).
  /// Throws pickplan::Error when Embree cannot create its device or scene, BudgetExceeded when
  /// `deadline` passes during the build (Embree's progress monitor cancels it).
  explicit RayCaster(const TriangleMesh& mesh, const Deadline& deadline = {});
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// Nearest hit in [tmin, tmax]. Both faces of a triangle are hit.
  /// Throws InputError for a ray with a non-finite or zero direction, a non-finite origin,
  /// or a NaN/negative tmin or NaN tmax. tmin > tmax is a valid, empty ray (no hit).
  RayHit intersect(const Ray& ray) const;

  /// Nearest hits of many rays at once, using Embree ray packets (16-wide where the CPU has
  /// native support, else 8-wide). hits.size() must equal rays.size(). The results equal
  /// those of intersect(const Ray&) ray by ray. Throws InputError as the single-ray version
  /// (before any ray is traced) or on a size mismatch.
  void intersect(std::span<const Ray> rays, std::span<RayHit> hits) const;

  /// True when anything lies on the ray within [tmin, tmax] (any hit, not the nearest; in
  /// Embree's float precision, so hits within ~1e-7 relative of tmin/tmax may go either way).
  bool occluded(const Ray& ray) const;

  /// Number of distinct surface crossings along the ray within [tmin, tmax]. A crossing that
  /// falls exactly on an edge or vertex shared by several triangles counts once (hits at the
  /// same double-precision distance are merged). For a ray starting outside a closed mesh,
  /// the count is even; an odd count means the origin is inside.
  int count_crossings(const Ray& ray) const;

  std::size_t num_triangles() const;  ///< triangles in the mesh it was built from
  std::size_t num_skipped() const;    ///< of those, left out as non-finite or degenerate
  double build_seconds() const;       ///< wall time of construction (device + scene build)
  /// Packet width intersect(span, span) uses: 16 or 8.
  int packet_width() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickplan::geometry
