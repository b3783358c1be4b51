#pragma once
// The one mesh hash of the disk caches keyed by a mesh (convex decompositions, sphere models,
// mesh covers).
#include "pickplan/core/cache.hpp"
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

/// Feeds a mesh's vertices and triangles (counts, then bytes) to a disk-cache key.
void hash_mesh(cache::Hasher& h, const TriangleMesh& mesh);

}  // namespace pickplan::geometry
