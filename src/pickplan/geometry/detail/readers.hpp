#pragma once
// Internal: raw readers produce a RawMesh in file units; mesh_io.cpp merges identical
// points, applies units and builds the TriangleMesh.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry::detail {

struct RawMesh {
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::string format;
  bool indexed = true;    ///< false for triangle soups (every corner its own vertex)
  bool has_unit = false;  ///< the file carried its unit and coordinates are already metres
  std::size_t ignored_primitives = 0;
  std::vector<std::string> warnings;  ///< without the file-name prefix
};

/// STL (binary or ASCII). `name` prefixes error messages. Throws InputError.
RawMesh read_stl(std::span<const std::uint8_t> bytes, std::string_view name);

/// Any assimp format. Reads from `path` when non-empty (so side files resolve), else from
/// `bytes` with `ext` as the format hint. The import runs in a forked child process so that
/// an assimp crash or hang (seen on malformed files) becomes an InputError; `timeout_s` ≤ 0
/// means no limit. Throws InputError.
RawMesh read_with_assimp(const std::string& path, std::span<const std::uint8_t> bytes,
                         std::string_view ext, std::string_view name, double timeout_s);
bool assimp_supports(std::string_view ext);

void write_stl(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);
void write_obj(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);
void write_ply(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);
void write_off(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out);

}  // namespace pickplan::geometry::detail
