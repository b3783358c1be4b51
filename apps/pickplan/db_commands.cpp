// `pickplan db build` (a grasp database for every object of a manifest, one shard of it) and
// `pickplan db merge` (shard databases into one).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "json_output.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/suggest.hpp"
#include "pickplan/db/build.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct BuildOptions {
  std::string manifest, hand, planner, db, preshape, shard;
  int n = 20, shard_count = 0;
  long max_candidates = 2000;
  std::uint64_t seed = 0;
  double object_budget = 600, budget = 86400;
  bool retry_incomplete = false;
};


std::string minutes_seconds(double s) {
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

int run_build(const Globals& g, const BuildOptions& o) {
  const Deadline deadline = g.deadline(o.budget);
  if (!(o.budget > 0)) throw InputError("--budget: must be a positive number of seconds");
  db::BuildSettings s;
  s.shard = o.shard.empty() ? db::shard_from_environment(o.shard_count)
                            : db::parse_shard(o.shard);
  if (!o.shard.empty() && o.shard_count > 0) {
    throw InputError("--shard and --shard-count: give one (--shard-count goes with an array "
                     "job's index in the environment)");
  }
  const auto entries = db::read_manifest(o.manifest);
  const auto hand = hand::load_hand_by_name(o.hand);
  s.planner = o.planner;
  s.n = o.n;
  s.max_candidates = o.max_candidates;
  s.seed = o.seed;
  s.preshape = o.preshape;
  s.object_budget_s = o.object_budget;
  s.deadline = deadline;
  s.retry_incomplete = o.retry_incomplete;
  (void)grasp::make_generator(o.planner);  // unknown planner → exit 2 before the database
  const std::string path = default_db_path(o.db);
  auto database = db::GraspDatabase::open(path, db::OpenMode::kCreate);
  ProgressLine line;
  if (line.enabled()) {
    s.progress = [&](std::size_t done, std::size_t total, long grasps, double t) {
      const double left = done > 0 ? t / static_cast<double>(done) *
                                         static_cast<double>(total - done)
                                   : 0;
      line.show("db build: " + std::to_string(done) + "/" + std::to_string(total) +
                " objects, " + std::to_string(grasps) + " grasps, " + minutes_seconds(left) +
                " left");
    };
  }
  const auto r = db::build_database(database, entries, hand, s);
  std::vector<const db::BuildOutcome*> problems;
  for (const auto& ob : r.objects) {
    if (ob.is_problem()) problems.push_back(&ob);
  }
  const std::string shard = std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  if (g.json) {
    json out = {{"manifest", o.manifest},
                {"db", db::display_name(path)},
                {"shard", shard},
                {"hand", hand.name},
                {"planner", o.planner},
                {"n", o.n},
                {"max_candidates", o.max_candidates},
                {"seed", o.seed},
                {"manifest_objects", entries.size()},
                {"time_s", g.elapsed_s()}};
    out.update(json::parse(db::to_json(r)));
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("shard %s: %zu of the manifest's %zu objects into %s\n", shard.c_str(),
                r.objects.size(), entries.size(), db::display_name(path).c_str());
    std::printf("  %-5s %-28s %-12s %7s %10s %8s\n", "line", "id", "status", "grasps",
                "candidates", "time s");
    for (const auto& ob : r.objects) {
      std::printf("  %-5d %-28s %-12s %7ld %10ld %8.2f\n", ob.entry->line,
                  (ob.id.empty() ? ob.entry->path.filename().string() : ob.id).c_str(),
                  ob.status.c_str(), ob.grasps, ob.candidates, ob.time_s);
    }
    std::string summary;
    for (const auto& [k, v] : r.counts()) summary += (summary.empty() ? "" : ", ") + k + " " + std::to_string(v);
    std::printf("%s; %ld grasps added in %.1f s\n", summary.c_str(), r.grasps_added, g.elapsed_s());
  }
  for (const auto* p : problems) {
    std::fprintf(stderr, "%s line %d (%s): %s — %s\n", o.manifest.c_str(), p->entry->line,
                 p->entry->path.string().c_str(), p->status.c_str(), p->message.c_str());
  }
  return problems.empty() ? 0 : 1;
}

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string out;
};

int run_merge(const Globals& g, const MergeOptions& o) {
  const std::string out_path = default_db_path(o.out);
  std::vector<fs::path> inputs;
  for (const auto& in : o.inputs) inputs.push_back(default_db_path(in));
  const auto r = db::merge_database_files(inputs, out_path);
  const auto& total = r.total;
  json per_input = json::array();
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    json one = {{"db", db::display_name(o.inputs[i])}};
    one.update(json::parse(db::to_json(r.per_input[i])));
    per_input.push_back(one);
  }
  if (g.json) {
    json out = {{"out", db::display_name(out_path)},
                {"inputs", per_input},
                {"grasps", r.grasps},
                {"time_s", g.elapsed_s()}};
    out.update(json::parse(db::to_json(total)));
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("merged %zu databases into %s: %ld runs added, %ld completed, %ld already there, "
                "%ld unfinished; %ld grasps added (%lld in all)\n",
                inputs.size(), db::display_name(out_path).c_str(), total.runs_added, total.runs_completed,
                total.runs_present, total.runs_unfinished, total.grasps_added,
                static_cast<long long>(r.grasps));
    if (total.runs_unfinished > 0) {
      std::fprintf(stderr,
                   "warning: %ld runs are unfinished (a shard was stopped); run its db build "
                   "again, then merge again\n",
                   total.runs_unfinished);
    }
  }
  return 0;
}

}  // namespace

void add_db_commands(CLI::App& app, Globals& g) {
  auto* dbg = app.add_subcommand("db", "build grasp databases for many objects; merge shards");
  dbg->require_subcommand(1);

  auto b = std::make_shared<BuildOptions>();
  auto* build = dbg->add_subcommand(
      "build", "plan grasps for every object of a manifest (one shard of it) into a database");
  build->add_option("--manifest", b->manifest, "manifest: one `PATH [UNIT] [ID]` a line, # comments")
      ->required();
  build->add_option("--hand", b->hand, hand_option_help())->required();
  build->add_option("--planner", b->planner,
                    "grasp planner: " + join_names(grasp::generator_names()))
      ->required();
  build->add_option("--n", b->n, "stop an object after this many distinct force-closure grasps")
      ->capture_default_str();
  build->add_option("--max-candidates", b->max_candidates,
                    "... or after this many candidates")
      ->capture_default_str();
  build->add_option("--seed", b->seed, "build seed (each object's seed derives from it and its id)")
      ->capture_default_str()
      ->check(kUnsignedInteger);
  build->add_option("--preshape", b->preshape, "open every candidate to this preshape");
  build->add_option("--db", b->db,
                    "grasp database: a SQLite file (created if missing) or a postgresql:// URL "
                    "(shards may share one; default $PICKPLAN_DB, else pickplan.db)");
  build->add_option("--shard", b->shard,
                    "I/N: plan objects k with k mod N = I (default: from SLURM_ARRAY_TASK_ID / "
                    "JOB_COMPLETION_INDEX, else 0/1)");
  build->add_option("--shard-count", b->shard_count,
                    "N, with the shard index from JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID");
  build->add_option("--object-budget", b->object_budget,
                    "safety net per object in seconds: an object it stops is stored incomplete")
      ->capture_default_str();
  build->add_option("--budget", b->budget,
                    "wall-clock budget of the whole build in seconds (what is left is resumed by "
                    "the next build)")
      ->capture_default_str();
  build->add_flag("--retry-incomplete", b->retry_incomplete,
                  "plan again objects stored as incomplete");
  build->add_flag("--json", g.json, "print JSON for machines");
  build->footer(
      "Example (4 shards, then one database):\n"
      "  for i in 0 1 2 3; do pickplan db build --manifest parts.txt --hand franka_hand \\\n"
      "      --planner antipodal --n 20 --db shard$i.db --shard $i/4 & done; wait\n"
      "  pickplan db merge shard0.db shard1.db shard2.db shard3.db -o parts.db\n"
      "Shards on many machines may also write to one PostgreSQL database at once:\n"
      "  pickplan db build ... --shard $i/4 --db postgresql://user@dbhost/grasps\n"
      "Exit codes: 0 every object of the shard complete, 1 some missing, failed, incomplete or\n"
      "not reached (listed on stderr), 2 bad input (manifest syntax, --shard, hand, planner).");
  build->callback([&g, b] { g.exit_code = guarded(g, [&] { return run_build(g, *b); }); });

  auto m = std::make_shared<MergeOptions>();
  auto* merge = dbg->add_subcommand("merge", "merge grasp databases (shards) into one");
  merge->add_option("INPUTS", m->inputs, "databases to merge (SQLite files or postgresql:// URLs)")
      ->required();
  merge->add_option("-o,--out", m->out,
                    "output database, a SQLite file or a postgresql:// URL (created if missing; "
                    "kept and added to if it exists)")
      ->required();
  merge->add_flag("--json", g.json, "print JSON for machines");
  merge->footer(
      "Runs are identified by object hash, hand, planner, settings and seed: a run already\n"
      "complete in the output is not copied again, and nothing in the output is changed.\n"
      "Exit codes: 0 merged, 2 bad input (not a grasp database, output among the inputs).");
  merge->callback([&g, m] { g.exit_code = guarded(g, [&] { return run_merge(g, *m); }); });
}

}  // namespace pickplan::cli
