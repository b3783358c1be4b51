#pragma once
// A disk cache of generated sphere models: generating one (covers and pair tables) takes
// seconds to a minute per robot, and its inputs — the robot's joints, link bodies, disabled
// pairs and the settings — decide it completely, so it is stored under a key hashed from
// them and read back on the next load. Cache files are derived data: an unreadable, damaged
// or foreign file is ignored (and replaced), never trusted.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "pickplan/collision/sphere_model.hpp"

namespace pickplan::collision {

/// The key of a sphere model made by generate_sphere_model(model, links, cover) followed by
/// add_pair_tables(…, tables, &links) over links.self_pairs: a hash of every input that
/// changes the result (joint tree, limits, body shapes and meshes, self pairs, settings,
/// the file format's version). 16 hex digits.
std::string sphere_model_key(const robot::RobotModel& model, const RobotBodies& links,
                             const SphereCoverSettings& cover, const PairTableSettings& tables);

/// The cache folder: $PICKPLAN_CACHE_DIR, else $XDG_CACHE_HOME/pickplan, else
/// $HOME/.cache/pickplan; empty when none is set.
std::filesystem::path sphere_cache_dir();

/// Writes `model` to `path` (a temporary file renamed into place, so readers never see half a
/// file). Returns false when it cannot be written; never throws for I/O.
bool save_sphere_model(const SphereModel& model, const std::filesystem::path& path);

/// Reads a file save_sphere_model wrote for a robot with `links` links; nullopt when the file
/// is missing, damaged, of another format version, or made for another link count.
std::optional<SphereModel> read_sphere_model(const std::filesystem::path& path,
                                             std::size_t links);

/// The disk-cache file of a mesh's inner cover in the mesh's own frame (cover_shape, for large
/// meshes): keyed by the mesh and the settings that shape it; empty without a cache folder.
std::filesystem::path mesh_cover_path(const geometry::TriangleMesh& mesh,
                                      const SphereCoverSettings& cover);
/// Writes a mesh cover as save_sphere_model writes spheres; false when it cannot be written.
bool save_mesh_cover(const std::vector<Sphere>& spheres, const std::filesystem::path& path);
/// Reads what save_mesh_cover wrote; nullopt when missing, damaged, empty or not finite.
std::optional<std::vector<Sphere>> read_mesh_cover(const std::filesystem::path& path);

}  // namespace pickplan::collision
