// `pickplan grasps eval`: re-score a stored grasp with the default scoring, as `grasp eval`
// scores a pose (same output), next to what the database holds.
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "grasp_eval.hpp"
#include "json_output.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/grasp/generator.hpp"
#include "stored_grasp.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct RescoreOptions {
  std::string db, mesh;
  std::int64_t id = -1;
};

int run_rescore(const Globals& g, const RescoreOptions& o) {
  const auto d = db::GraspDatabase::open(default_db_path(o.db), db::OpenMode::kReadOnly);
  const auto s = d.get_grasp(o.id);
  if (!s) {
    throw InputError("grasp " + std::to_string(o.id) + ": no such id in " + d.path().string() +
                     "; `pickplan grasps list` shows the ids");
  }
  StoredHands hands(d);
  const auto& h = hands.require(s->hand_id, "re-scoring the grasp");
  const auto loaded = load_stored_object(g, d, s->object_id, o.mesh);
  const auto& gr = s->grasp;
  grasp::GraspEvalSettings es;
  es.closing.preshape = gr.preshape;
  // As the planner closed it: articulated hands approach along the TCP's z axis (here from the
  // stored pose, where they stopped) and rest on the palm where it touches.
  es.approach = grasp::places_by_approach(h);
  const std::string object = d.object(s->object_id)->name;
  const json extra = {{"db", d.path().string()},
                      {"id", gr.id},
                      {"stored",
                       {{"force_closure", gr.quality.force_closure},
                        {"epsilon", number_or_null(gr.quality.epsilon)},
                        {"contacts", gr.contacts.size()}}}};
  return print_evaluation(g, {object, loaded, h, gr.pose, es, nullptr}, extra);
}

}  // namespace

void add_grasps_eval_command(CLI::App& grasps, Globals& g) {
  auto o = std::make_shared<RescoreOptions>();
  auto* ev = grasps.add_subcommand(
      "eval", "re-score a stored grasp: close the hand at its pose and score it as grasp eval");
  ev->add_option("--id", o->id, "grasp id (from `grasps list`)")->required()->check(kDatabaseId);
  ev->add_option("--db", o->db,
                 "grasp database: a SQLite file or a postgresql:// URL (default: $PICKPLAN_DB, "
                 "else pickplan.db in the working directory)");
  ev->add_option("--mesh", o->mesh,
                 "the object's mesh file (default: the file recorded when the grasp was planned; "
                 "its triangles must be the stored object's)");
  ev->add_flag("--json", g.json, "print JSON for machines");
  ev->footer(
      "Example:\n  pickplan grasps eval --db grasps.db --id 17 --json\n"
      "Output: as `pickplan grasp eval`, plus db, id and stored (the database's force closure,\n"
      "epsilon and contact count). Exit codes: 0 scored, 2 bad input (unknown id, the hand\n"
      "file or the mesh not found or not the stored one).");
  ev->callback([&g, o] { g.exit_code = guarded(g, [&] { return run_rescore(g, *o); }); });
}

}  // namespace pickplan::cli
