#pragma once
// Random points on a mesh surface: uniform (area weighted) and Poisson-disk (blue noise).
//
// Every function is seeded: the same mesh, settings and seed give the same samples on every
// platform (pickplan::Rng, no std:: distributions).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

struct SurfaceSample {
  Vec3 point = Vec3::Zero();   ///< on triangle `triangle` (metres)
  Vec3 normal = Vec3::Zero();  ///< that triangle's unit face normal
  std::uint32_t triangle = 0;  ///< index into mesh.triangles()
};

/// `n` independent points distributed uniformly over the surface area: a triangle is picked
/// with probability proportional to its area (binary search in the cumulative areas), then a
/// point uniformly inside it (barycentrics from the square-root trick). Triangles with zero
/// area or non-finite corners are never picked.
/// Throws InputError when the mesh has no area (no triangles, all degenerate).
std::vector<SurfaceSample> sample_surface(const TriangleMesh& mesh, std::size_t n,
                                          std::uint64_t seed);

struct PoissonDiskSettings {
  /// Minimum Euclidean (straight-line, not geodesic) distance between two samples, metres.
  /// 0 = derive it from target_count (see poisson_disk_radius_for_count).
  double radius = 0;
  /// With radius = 0: the wanted number of samples (> 0 required). With radius > 0: an upper
  /// bound on the output size, 0 meaning "as many as fit".
  std::size_t target_count = 0;
  std::uint64_t seed = 0;
  /// Size of the candidate pool as a multiple of the expected output size (>= 1). Larger
  /// pools give denser, closer-to-maximal packings at proportional cost.
  double oversampling = 8;
};

/// Poisson-disk sampling by sample elimination in candidate order ("dart throwing" over a
/// finite pool):
///   1. a pool of area-weighted uniform candidates is drawn exactly as in sample_surface,
///      its size oversampling x (target_count, or when that is 0 the hexagonal-packing bound
///      2 A / (sqrt(3) r^2) for total area A);
///   2. the candidates are visited in the order drawn and each is kept when no kept sample
///      lies closer than `radius` (3-d distance), found with a uniform hash grid of cell size
///      `radius` (only the 27 neighbouring cells are searched);
///   3. it stops when the pool is exhausted or target_count samples are kept.
/// Every pair of returned samples is at least `radius` apart. Because candidates are
/// i.i.d. uniform, the kept set is spatially uniform and its size approaches the random
/// sequential adsorption limit (about 0.70 A / r^2 on flat regions) as the pool grows.
/// Deterministic for a given seed.
/// Throws InputError for a mesh without area, a negative or non-finite radius, radius = 0
/// with target_count = 0, oversampling < 1, or a pool that would exceed 2^28 candidates.
std::vector<SurfaceSample> sample_poisson_disk(const TriangleMesh& mesh,
                                               const PoissonDiskSettings& settings);

/// The radius sample_poisson_disk uses when settings.radius = 0: chosen so that a pool of
/// 8 x target_count candidates on a surface of area `area` typically keeps slightly more than
/// target_count samples (the output is then capped at target_count).
/// Throws InputError when area is not positive and finite or target_count is 0.
double poisson_disk_radius_for_count(double area, std::size_t target_count);

}  // namespace pickplan::geometry
