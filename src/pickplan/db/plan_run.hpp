#pragma once
// One grasp planner run stored in the database (`pickplan grasps plan --db`,
// pickplan.plan_grasps(..., db=...)): the object and hand recorded, the run begun (or found),
// the planner run into it with plan_into_run (build.hpp).
//
//   const auto settings = db::plan_run_settings(n, budget_s, preshape, gen->settings_json());
//   const auto begun = db::begin_plan_run(db, db::make_object_record(loaded, path), hand,
//                                         "antipodal", settings, seed);
//   if (begun.state != db::RunState::kFinished)
//     r = db::plan_into_run(db, begun.run.id, settings, *gen, ctx, hand, plan_settings);
#include <cstdint>
#include <string>

#include "pickplan/db/grasp_db.hpp"

namespace pickplan::db {

/// The run-identity JSON of a single planner run: n, budget_s, preshape and the generator's
/// settings (its settings_json()).
std::string plan_run_settings(int n, double budget_s, const std::string& preshape,
                              const std::string& generator_settings);

/// Records `object` and `hand` (upsert) and begins the run of `planner` with `run_settings`
/// and `seed` on them: a new run, an unfinished identical one resumed, or an identical finished
/// one returned as it is (kFinished: nothing to plan).
BeginRunResult begin_plan_run(GraspDatabase& db, const ObjectRecord& object,
                              const hand::HandModel& hand, const std::string& planner,
                              const std::string& run_settings, std::uint64_t seed);

/// "new", "resumed" or "finished".
const char* to_string(RunState state);

}  // namespace pickplan::db
