// `pickplan grasps plan`: run a grasp candidate generator on an object with a hand.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "json_output.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/suggest.hpp"
#include "pickplan/db/build.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/db/plan_run.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct PlanOptions {
  std::string object, unit = "auto", hand, planner, db, preshape;
  int n = 100;
  double budget = 10;
  std::uint64_t seed = 0;
};

int run_plan(const Globals& g, const PlanOptions& o) {
  if (o.n <= 0) {
    throw InputError("--n " + std::to_string(o.n) + ": must be at least 1 (grasps to find)");
  }
  if (!(o.budget > 0)) throw InputError("--budget: must be a positive number of seconds");
  const auto gen = grasp::make_generator(o.planner);  // unknown planner → exit 2 before loading
  const auto h = hand::load_hand_by_name(o.hand);
  // --budget covers the whole command: starting, loading, the object context and planning.
  const Deadline deadline = g.deadline(o.budget);
  const auto loaded = load_object_mesh(g, o.object, o.unit, deadline);
  if (deadline.expired()) {
    throw BudgetExceeded(o.object + ": the budget ran out after loading the mesh (" +
                         std::to_string(loaded.load_time_s) + " s); give a larger --budget");
  }
  const grasp::ObjectContext ctx(loaded.mesh, deadline);
  grasp::PlanSettings s;
  s.n = o.n;
  s.budget_s = std::max(deadline.remaining_s(), 1e-6);  // > 0: a zero budget means none
  s.seed = o.seed;
  s.preshape = o.preshape;
  if (::isatty(STDERR_FILENO)) {
    s.progress = [&](long cand, long found, double t) {
      std::fprintf(stderr, "\r%s: %ld candidates, %ld/%d grasps, %.1f s ", o.planner.c_str(), cand,
                   found, o.n, t);
      std::fflush(stderr);
    };
  }
  // --db: the run is stored (object by content hash, hand, planner settings + seed); every
  // grasp is committed as it is found, so a killed run keeps its grasps. An identical finished
  // run is not planned again.
  std::optional<db::GraspDatabase> database;
  std::int64_t run_id = -1;
  db::RunState state = db::RunState::kNew;
  const std::string run_settings =
      db::plan_run_settings(o.n, o.budget, o.preshape, gen->settings_json());
  if (!o.db.empty()) {
    database.emplace(db::GraspDatabase::open(o.db, db::OpenMode::kCreate));
    const auto begun = db::begin_plan_run(*database, db::make_object_record(loaded, o.object), h,
                                          o.planner, run_settings, o.seed);
    run_id = begun.run.id;
    state = begun.state;
    if (state == db::RunState::kFinished) {
      const auto& run = begun.run;
      db::GraspQuery q;
      q.run_id = run_id;
      const auto stored = database->query_grasps(q);
      if (g.json) {
        json ids = json::array();
        for (const auto& sg : stored) ids.push_back(sg.grasp.id);
        std::cout << json{{"object", o.object},
                          {"hand", h.name},
                          {"planner", o.planner},
                          {"seed", o.seed},
                          {"db", db::display_name(o.db)},
                          {"run_id", run_id},
                          {"run_state", "finished"},
                          {"status", run.status},
                          {"candidates", run.summary.candidates},
                          {"force_closure", run.summary.force_closure},
                          {"fc_ratio", run.summary.candidates > 0
                                           ? static_cast<double>(run.summary.force_closure) /
                                                 static_cast<double>(run.summary.candidates)
                                           : 0.0},
                          {"distinct_fc", run.summary.distinct_fc},
                          {"time_s", number_or_null(run.summary.time_s)},
                          {"grasp_ids", ids}}
                         .dump(2)
                  << "\n";
      } else {
        std::printf(
            "already planned: run %lld in %s holds %zu grasps (pickplan grasps list "
            "--db %s)\n",
            static_cast<long long>(run_id), db::display_name(o.db).c_str(), stored.size(),
            db::display_name(o.db).c_str());
      }
      return stored.empty() ? 1 : 0;
    }
  }
  // With --db, every grasp is committed as it is found and the run finished with the summary.
  const auto r = database ? db::plan_into_run(*database, run_id, run_settings, *gen, ctx, h, s)
                          : grasp::plan_grasps(*gen, ctx, h, s);
  if (s.progress) std::fprintf(stderr, "\r\033[K");
  if (g.json) {
    json grasps = json::array();
    const auto links = link_names(h);
    for (std::size_t i = 0; i < r.grasps.size(); ++i) {
      const auto& gr = r.grasps[i];
      grasps.push_back({{"index", i},
                        {"rank", gr.rank},
                        {"score", gr.quality.score},
                        {"grasp_type", gr.grasp_type},
                        {"pose", pose_json(gr.pose)},
                        {"start_point_m", vec_json(gr.start_point)},
                        {"approach", vec_json(gr.approach)},
                        {"roll_rad", gr.roll},
                        {"preshape", gr.preshape},
                        {"preshape_q", gr.preshape_q},
                        {"final_q", gr.final_q},
                        {"force_closure", gr.quality.force_closure},
                        {"epsilon", gr.quality.epsilon},
                        {"norm", gr.quality.norm},
                        {"contacts", contacts_json(gr.contacts, links)},
                        {"candidate_index", gr.candidate_index}});
    }
    json out = {{"object", o.object},
                {"unit", std::string(geometry::to_string(loaded.unit_assumed))},
                {"unit_guessed", loaded.unit_guessed},
                {"size_warning",
                 loaded.size_warning.empty() ? json() : json(loaded.size_warning)},
                {"hand", h.name},
                {"planner", r.planner},
                {"seed", r.seed},
                {"n", o.n},
                {"budget_s", o.budget},
                {"status", std::string(to_string(r.status))},
                {"candidates", r.candidates},
                {"collision_rejected", r.collision_rejected},
                {"missed", r.missed},
                {"force_closure", r.force_closure},
                {"fc_ratio", r.fc_ratio},
                {"distinct_fc", r.distinct_fc},
                {"time_s", g.elapsed_s()},
                {"load_s", loaded.load_time_s},
                {"context_s", ctx.build_s},
                {"plan_s", r.time_s},
                {"prepare_s", r.prepare_s},
                {"settings", json::parse(r.settings_json)},
                {"stats", json::parse(r.stats_json)},
                {"grasps", grasps}};
    if (database) {
      out["db"] = db::display_name(o.db);
      out["run_id"] = run_id;
      out["run_state"] = db::to_string(state);
    }
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("planner         %s (seed %llu)\nhand            %s\nstatus          %s\n",
                r.planner.c_str(), static_cast<unsigned long long>(r.seed), h.name.c_str(),
                std::string(to_string(r.status)).c_str());
    std::printf("candidates      %ld (%ld still colliding after the retreat, %ld missed)\n",
                r.candidates, r.collision_rejected, r.missed);
    std::printf(
        "force closure   %ld (%.1f %%)\ndistinct FC     %ld\ntime            %.3f s (loading "
        "%.3f s, object context %.3f s, planning %.3f s of which preparation %.3f s)\n",
        r.force_closure, 100 * r.fc_ratio, r.distinct_fc, g.elapsed_s(), loaded.load_time_s,
        ctx.build_s, r.time_s, r.prepare_s);
    const std::size_t show = std::min<std::size_t>(r.grasps.size(), 5);
    if (show > 0) std::printf("best grasps     (rank, TCP position m, epsilon, score)\n");
    for (std::size_t i = 0; i < show; ++i) {
      const auto& p = r.grasps[i].pose.translation();
      std::printf("  %d  %-18s % .4f % .4f % .4f  %.4f  %.4f\n", r.grasps[i].rank,
                  r.grasps[i].grasp_type.c_str(), p.x(), p.y(), p.z(),
                  r.grasps[i].quality.epsilon, r.grasps[i].quality.score);
    }
  }
  return r.distinct_fc > 0 ? 0 : 1;
}

}  // namespace

void add_grasps_plan_command(CLI::App& grasps, Globals& g) {
  auto o = std::make_shared<PlanOptions>();
  auto* plan = grasps.add_subcommand(
      "plan", "generate grasp candidates on an object, close the hand, keep distinct FC grasps");
  plan->add_option("OBJECT", o->object, "object mesh")->required();
  plan->add_option("--unit", o->unit, "unit of the mesh file: auto, m, cm, mm, in")
      ->capture_default_str();
  plan->add_option("--hand", o->hand, hand_option_help())->required();
  plan->add_option("--planner", o->planner, "grasp planner: " + join_names(grasp::generator_names()))
      ->required();
  plan->add_option("--n", o->n, "stop after this many distinct force-closure grasps")
      ->capture_default_str();
  plan->add_option("--budget", o->budget, "wall-clock budget in seconds")->capture_default_str();
  plan->add_option("--preshape", o->preshape,
                   "open every candidate to this preshape (default: the generator's choice, else "
                   "the hand's default_preshape, else 'open')");
  plan->add_option("--seed", o->seed, "seed of the generator")
      ->capture_default_str()
      ->check(kUnsignedInteger);
  plan->add_option("--db", o->db,
                   "store the run and its grasps in this grasp database: a SQLite file (created "
                   "if missing) or a postgresql:// URL (an identical finished run is not planned "
                   "again)");
  plan->add_flag("--json", g.json, "print JSON for machines");
  plan->footer(
      "Example:\n"
      "  pickplan grasps plan data/objects/bracket.stl --hand franka_hand \\\n"
      "      --planner medial-grid --n 50 --budget 2 --seed 1 --json\n"
      "Exit codes: 0 grasps found, 1 none found, 2 bad input (missing mesh, unknown hand or\n"
      "planner, --n < 1, open mesh for the medial planners).");
  plan->callback([&g, o] { g.exit_code = guarded(g, [&] { return run_plan(g, *o); }); });
}

}  // namespace pickplan::cli
