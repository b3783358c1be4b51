#include "stored_grasp.hpp"

#include <filesystem>
#include <iostream>

#include "json_output.hpp"
#include "pickplan/core/error.hpp"

namespace pickplan::cli {

namespace fs = std::filesystem;

const StoredHand& StoredHands::get(std::int64_t hand_id) {
  auto it = hands_.find(hand_id);
  if (it != hands_.end()) return it->second;
  StoredHand s;
  const auto rec = db_.hand(hand_id);
  if (!rec) {
    s.problem = "hand id " + std::to_string(hand_id) + " is not in " + db_.path().string();
    return hands_.emplace(hand_id, std::move(s)).first->second;
  }
  std::error_code ec;
  const bool file_there = !rec->file_path.empty() && fs::is_regular_file(rec->file_path, ec);
  try {
    s.model = file_there ? hand::load_hand(rec->file_path) : hand::load_hand_by_name(rec->name);
    if (db::make_hand_record(*s.model).file_hash != rec->file_hash) {
      s.problem = "hand '" + rec->name + "': its file " + s.model->yaml.string() +
                  " changed since the grasps were stored (its hash differs); using it as it is now";
    }
  } catch (const InputError& e) {
    s.model.reset();
    s.problem = "hand '" + rec->name + "' of the stored grasps: " +
                (file_there || rec->file_path.empty()
                     ? std::string(e.what())
                     : "its file " + rec->file_path + " is gone and " + e.what());
  }
  return hands_.emplace(hand_id, std::move(s)).first->second;
}

const hand::HandModel& StoredHands::require(std::int64_t hand_id, const std::string& what) {
  const bool first = !hands_.contains(hand_id);
  const StoredHand& s = get(hand_id);
  if (!s.model) {
    throw InputError(s.problem + "; " + what +
                     " needs the hand file: restore it, or set PICKPLAN_DATA to the data folder "
                     "that holds the shipped hands");
  }
  if (first && !s.problem.empty()) std::cerr << "warning: " << s.problem << "\n";
  return *s.model;
}

const std::vector<std::string>& StoredHands::link_names(std::int64_t hand_id) {
  auto it = links_.find(hand_id);
  if (it != links_.end()) return it->second;
  const StoredHand& s = get(hand_id);
  if (!s.problem.empty()) {
    std::cerr << "warning: " << s.problem << (s.model ? "" : "; contact links are null (not known)")
              << "\n";
  }
  return links_.emplace(hand_id, s.model ? cli::link_names(*s.model) : std::vector<std::string>{})
      .first->second;
}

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
