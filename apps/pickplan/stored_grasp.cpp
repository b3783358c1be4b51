#include "stored_grasp.hpp"

#include <filesystem>
#include <iostream>

#include "json_output.hpp"
#include "pickplan/core/error.hpp"

namespace pickplan::cli {

namespace fs = std::filesystem;

StoredHands::StoredHands(const db::GraspDatabase& d)
    : db::StoredHands(d, [](const std::string& m) { std::cerr << "warning: " << m << "\n"; }) {}

geometry::MeshLoadResult load_stored_object(const Globals& g, const db::GraspDatabase& d,
                                            std::int64_t object_id, const std::string& mesh_flag) {
  const auto rec = d.object(object_id);
  if (!rec)
    throw InputError("object id " + std::to_string(object_id) + " is not in " + d.path().string());
  const std::string path = mesh_flag.empty() ? rec->source_path : mesh_flag;
  std::error_code ec;
  if (mesh_flag.empty() && !fs::is_regular_file(path, ec)) {
    throw InputError("object '" + rec->name + "': its mesh file " + path +
                     " (as recorded when the grasps were planned) is not there; pass the mesh "
                     "with --mesh FILE");
  }
  auto loaded = load_object_mesh(g, path, rec->unit);
  if (loaded.mesh.empty() || !loaded.mesh.all_finite() ||
      db::mesh_content_hash(loaded.mesh) != rec->hash) {
    throw InputError(path + " (read in " + rec->unit + ") is not the object '" + rec->name +
                     "' the grasps were planned on (its triangles hash to another value than " +
                     rec->hash.substr(0, 12) + "…); pass that object's mesh with --mesh FILE");
  }
  return loaded;
}

}  // namespace pickplan::cli
