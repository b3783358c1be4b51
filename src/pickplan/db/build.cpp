#include "pickplan/db/build.hpp"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/geometry/mesh_io.hpp"

namespace pickplan::db {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string where(const fs::path& file, int line) {
  return file.string() + ":" + std::to_string(line) + ": ";
}

/// Splits a manifest line into words: spaces/tabs separate, "..." quotes (no escapes), `#`
/// outside quotes ends the line.
std::vector<std::string> split_manifest_line(std::string_view s, const std::string& at) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i >= s.size() || s[i] == '#') break;
    std::string w;
    if (s[i] == '"') {
      const auto close = s.find('"', i + 1);
      if (close == std::string_view::npos) {
        throw InputError(at + "the quote that starts at column " + std::to_string(i + 1) +
                         " is not closed; end the path with \"");
      }
      w = std::string(s.substr(i + 1, close - i - 1));
      i = close + 1;
      if (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r' && s[i] != '#') {
        throw InputError(at + "text right after a closing quote; put a space after it");
      }
      if (w.empty()) throw InputError(at + "an empty path \"\"");
    } else {
      while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r' && s[i] != '#') {
        w.push_back(s[i++]);
      }
    }
    words.push_back(std::move(w));
  }
  return words;
}

bool valid_id(std::string_view id) {
  if (id.empty() || id.size() > 128) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '-' || c == '_' || c == '.' || c == '+';
  });
}

int parse_int(std::string_view text, std::string_view what) {
  if (text.empty() || text.size() > 9 ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    throw InputError(std::string(what) + ": '" + std::string(text) +
                     "' is not a non-negative integer");
  }
  return std::stoi(std::string(text));
}

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : nullptr;
}

}  // namespace

std::vector<ManifestEntry> read_manifest(const fs::path& file, const ManifestLimits& limits) {
  const std::string text = read_regular_file(file, "manifest", limits.max_bytes);
  const fs::path base = file.parent_path();
  std::vector<ManifestEntry> out;
  std::map<std::string, int> id_line;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    auto eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    const std::string_view line(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::string at = where(file, line_no);
    if (line.size() > limits.max_line_chars) {
      throw InputError(at + "the line has " + std::to_string(line.size()) +
                       " characters; a manifest line holds at most " +
                       std::to_string(limits.max_line_chars));
    }
    if (line.find('\0') != std::string_view::npos) {
      throw InputError(at + "a NUL byte: a manifest is a text file, one `PATH [UNIT] [ID]` a line");
    }
    const auto words = split_manifest_line(line, at);
    if (words.empty()) continue;
    if (words.size() > 3) {
      throw InputError(at + std::to_string(words.size()) +
                       " columns; a line is `PATH [UNIT] [ID]` (quote a path with spaces)");
    }
    ManifestEntry e;
    e.line = line_no;
    e.index = out.size();
    const fs::path p(words[0]);
    e.path = p.is_absolute() || base.empty() ? p : base / p;
    if (words.size() >= 2) {
      e.unit = words[1];
      try {
        (void)geometry::parse_length_unit(e.unit);
      } catch (const InputError& err) {
        throw InputError(at + "unit '" + e.unit + "': " + err.what() +
                         " (the second column is the unit: auto, m, cm, mm, in)");
      }
    }
    if (words.size() == 3) {
      e.id = words[2];
      if (!valid_id(e.id)) {
        throw InputError(at + "id '" + e.id +
                         "': use 1 ... 128 characters of letters, digits and - _ . +");
      }
      const auto [it, fresh] = id_line.emplace(e.id, line_no);
      if (!fresh) {
        throw InputError(at + "id '" + e.id + "' is already used on line " +
                         std::to_string(it->second) + "; every object needs its own id");
      }
    }
    if (out.size() >= limits.max_objects) {
      throw InputError(at + "more than " + std::to_string(limits.max_objects) +
                       " objects; split the manifest");
    }
    out.push_back(std::move(e));
  }
  if (out.empty()) {
    throw InputError(file.string() +
                     ": the manifest lists no object; write one `PATH [UNIT] [ID]` a line");
  }
  return out;
}

Shard parse_shard(std::string_view text, std::string_view what) {
  const auto slash = text.find('/');
  const std::string shown = std::string(what) + " " + std::string(text);
  if (slash == std::string_view::npos) {
    throw InputError(shown + ": give I/N, shard I of N counted from 0 (e.g. 0/4 ... 3/4)");
  }
  Shard s;
  s.index = parse_int(text.substr(0, slash), shown);
  s.count = parse_int(text.substr(slash + 1), shown);
  if (s.count < 1) throw InputError(shown + ": the shard count N must be at least 1");
  if (s.index >= s.count) {
    throw InputError(shown + ": the shard index must be 0 ... " + std::to_string(s.count - 1) +
                     " (I/N counts I from 0)");
  }
  return s;
}

Shard shard_from_environment(int count) {
  if (count < 0) throw InputError("--shard-count: must be at least 1");
  if (const char* id = env("SLURM_ARRAY_TASK_ID")) {
    int task = parse_int(id, "SLURM_ARRAY_TASK_ID");
    const char* min = env("SLURM_ARRAY_TASK_MIN");
    const char* step = env("SLURM_ARRAY_TASK_STEP");
    const int lo = min ? parse_int(min, "SLURM_ARRAY_TASK_MIN") : 0;
    const int st = step ? std::max(1, parse_int(step, "SLURM_ARRAY_TASK_STEP")) : 1;
    if (task < lo || (task - lo) % st != 0) {
      throw InputError("SLURM_ARRAY_TASK_ID " + std::to_string(task) +
                       " is not in the array's range (min " + std::to_string(lo) + ", step " +
                       std::to_string(st) + ")");
    }
    task = (task - lo) / st;
    int n = count;
    if (n == 0) {
      const char* c = env("SLURM_ARRAY_TASK_COUNT");
      if (c == nullptr) {
        throw InputError(
            "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not; give --shard-count "
            "N or --shard I/N");
      }
      n = parse_int(c, "SLURM_ARRAY_TASK_COUNT");
    }
    return parse_shard(std::to_string(task) + "/" + std::to_string(n),
                       "the Slurm array task");
  }
  if (const char* k = env("JOB_COMPLETION_INDEX")) {
    if (count == 0) {
      throw InputError(
          "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but not the number of shards; "
          "give --shard-count N (the Job's completions)");
    }
    return parse_shard(std::to_string(parse_int(k, "JOB_COMPLETION_INDEX")) + "/" +
                           std::to_string(count),
                       "JOB_COMPLETION_INDEX");
  }
  if (count > 0) {
    throw InputError("--shard-count " + std::to_string(count) +
                     " without an array job's index (SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX); "
                     "give --shard I/N");
  }
  return {};
}

std::vector<int> assign_shards(std::span<const ManifestEntry> entries, int count) {
  if (count < 1) throw InputError("the shard count must be at least 1");
  std::vector<std::uintmax_t> size(entries.size(), 0);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto f = try_check_regular_file(entries[i].path, kMaxInputFileBytes);
    if (f.problem == FileProblem::kNone || f.problem == FileProblem::kTooLarge) size[i] = f.size;
  }
  std::vector<std::size_t> order(entries.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return size[a] > size[b]; });
  std::vector<std::uintmax_t> load(static_cast<std::size_t>(count), 0);
  std::vector<int> out(entries.size(), 0);
  for (const std::size_t i : order) {
    const auto k = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    out[i] = static_cast<int>(k);
    load[k] += size[i];
  }
  return out;
}

std::uint64_t object_seed(std::uint64_t seed, std::string_view id) {
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64
  for (const unsigned char c : id) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  std::uint64_t z = seed ^ h;  // SplitMix64 finaliser
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::string default_object_id(const fs::path& path, const std::string& mesh_hash) {
  std::string stem = path.stem().string();
  for (char& c : stem) {
    if (!valid_id(std::string_view(&c, 1))) c = '_';
  }
  if (stem.empty()) stem = "object";
  if (stem.size() > 110) stem.resize(110);
  return stem + "-" + mesh_hash.substr(0, 8);
}

std::string build_run_settings(int n, long max_candidates, const std::string& preshape,
                               std::uint64_t build_seed, const std::string& generator_settings) {
  return json{{"n", n},
              {"max_candidates", max_candidates},
              {"preshape", preshape},
              {"build_seed", build_seed},
              {"generator", json::parse(generator_settings)}}
      .dump();
}

grasp::PlanResult plan_into_run(GraspDatabase& db, std::int64_t run_id,
                                const std::string& run_settings,
                                grasp::CandidateGenerator& generator,
                                const grasp::ObjectContext& object, const hand::HandModel& hand,
                                grasp::PlanSettings s,
                                const std::function<bool(const grasp::PlanResult&)>& finish) {
  s.on_grasp = [&](const grasp::Grasp& g) {
    grasp::Grasp stored = g;
    stored.planner_settings = run_settings;  // the run's identity
    db.add_grasp(run_id, stored);
  };
  auto r = grasp::plan_grasps(generator, object, hand, s);
  if (!finish || finish(r)) {
    RunSummary sum;
    sum.status = r.status;
    sum.time_s = r.time_s;
    sum.timings_json = json{{"prepare_s", r.prepare_s}}.dump();
    sum.candidates = r.candidates;
    sum.evaluated = r.candidates - r.collision_rejected;
    sum.force_closure = r.force_closure;
    sum.distinct_fc = r.distinct_fc;
    db.finish_run(run_id, sum);
  }
  return r;
}

bool BuildOutcome::is_problem() const {
  return status != "planned" && status != "resumed" && status != "present";
}

namespace {

/// One object of the shard: load, identify, skip/resume/plan.
void build_one(GraspDatabase& db, std::int64_t hand_id, const hand::HandModel& hand,
               const BuildSettings& s, grasp::CandidateGenerator& gen, BuildOutcome& o) {
  const ManifestEntry& e = *o.entry;
  const auto check = try_check_regular_file(e.path, kMaxInputFileBytes);
  if (check.problem == FileProblem::kMissing) {
    o.status = "missing";
    o.message = e.path.string() + ": no such file (manifest line " + std::to_string(e.line) + ")";
    return;
  }
  geometry::MeshLoadResult loaded;
  try {
    geometry::MeshLoadSettings ls;
    ls.unit = geometry::parse_length_unit(e.unit);
    ls.deadline = s.deadline;
    loaded = geometry::load_mesh(e.path, ls);
    auto record = make_object_record(loaded, e.path);
    o.id = e.id.empty() ? default_object_id(e.path, record.hash) : e.id;
    record.name = o.id;
    o.seed = object_seed(s.seed, o.id);
    RunRequest req;
    req.object_id = db.upsert_object(record);
    if (const auto stored = db.object(req.object_id); stored && stored->name != o.id) {
      o.message = "the same mesh is stored as object '" + stored->name +
                  "' (the name it was first stored under); its grasps are listed there";
    }
    req.hand_id = hand_id;
    req.planner = s.planner;
    req.settings_json = build_run_settings(s.n, s.max_candidates, s.preshape, s.seed,
                                           gen.settings_json());
    req.seed = o.seed;
    auto begun = db.begin_run(req);
    if (begun.state == RunState::kFinished && begun.run.status == "timeout" &&
        s.retry_incomplete) {
      req.redo = true;
      begun = db.begin_run(req);
    }
    o.run_id = begun.run.id;
    if (begun.state == RunState::kFinished) {
      o.grasps = begun.run.grasp_count;
      o.candidates = begun.run.summary.candidates;
      if (begun.run.status == "timeout") {
        o.status = "incomplete";
        o.message = "stored as incomplete by an earlier build (its object budget ran out); "
                    "--retry-incomplete plans it again";
      } else {
        o.status = "present";
      }
      return;
    }
    const grasp::ObjectContext ctx(std::move(loaded.mesh), s.deadline);
    grasp::PlanSettings ps;
    ps.n = s.n;
    ps.max_candidates = s.max_candidates;
    ps.seed = o.seed;
    ps.preshape = s.preshape;
    ps.budget_s = std::max(1e-6, std::min(s.object_budget_s, s.deadline.remaining_s()));
    const auto r = plan_into_run(db, o.run_id, req.settings_json, gen, ctx, hand, ps,
                                 [&](const grasp::PlanResult& pr) {
                                   return pr.status != Status::kTimeout || !s.deadline.expired();
                                 });
    o.candidates = r.candidates;
    o.grasps = db.run(o.run_id)->grasp_count;
    o.added = o.grasps - begun.run.grasp_count;
    if (r.status == Status::kTimeout && s.deadline.expired()) {
      o.status = "interrupted";
      o.message = "the build's budget ran out while planning it; the next build resumes it";
    } else if (r.status == Status::kTimeout) {
      o.status = "incomplete";
      o.message = "the object budget (" + std::to_string(s.object_budget_s) +
                  " s) ran out before the stop rule; stored as incomplete";
    } else {
      o.status = begun.state == RunState::kResumed ? "resumed" : "planned";
    }
  } catch (const BudgetExceeded& err) {
    o.status = o.run_id >= 0 ? "interrupted" : "not_started";
    o.message = err.what();
  } catch (const InputError& err) {
    o.status = "failed";
    o.message = err.what();
  }
}

}  // namespace

BuildResult build_database(GraspDatabase& db, std::span<const ManifestEntry> entries,
                           const hand::HandModel& hand, const BuildSettings& s) {
  if (s.n <= 0) throw InputError("--n " + std::to_string(s.n) + ": must be at least 1");
  if (s.max_candidates <= 0) {
    throw InputError("--max-candidates " + std::to_string(s.max_candidates) +
                     ": must be at least 1");
  }
  if (!(s.object_budget_s > 0)) {
    throw InputError("--object-budget: must be a positive number of seconds");
  }
  if (s.shard.count < 1 || s.shard.index < 0 || s.shard.index >= s.shard.count) {
    throw InputError("shard " + std::to_string(s.shard.index) + "/" +
                     std::to_string(s.shard.count) + " is not a shard");
  }
  auto gen = grasp::make_generator(s.planner);
  if (!s.preshape.empty()) (void)hand.preshape(s.preshape);
  const Stopwatch clock;
  BuildResult result;
  const std::int64_t hand_id = db.upsert_hand(make_hand_record(hand));
  std::vector<const ManifestEntry*> mine;
  const auto shard_of = assign_shards(entries, s.shard.count);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (shard_of[i] == s.shard.index) mine.push_back(&entries[i]);
  }
  for (const ManifestEntry* e : mine) {
    BuildOutcome o;
    o.entry = e;
    const Stopwatch t;
    if (s.deadline.expired()) {
      o.status = "not_started";
      o.message = "the build's budget ran out first; the next build plans it";
    } else {
      build_one(db, hand_id, hand, s, *gen, o);
      result.grasps_added += o.added;
    }
    o.time_s = t.seconds();
    result.objects.push_back(std::move(o));
    if (s.progress) s.progress(result.objects.size(), mine.size(), result.grasps_added,
                               clock.seconds());
  }
  result.time_s = clock.seconds();
  return result;
}

std::map<std::string, long> BuildResult::counts() const {
  std::map<std::string, long> out;
  for (const auto& ob : objects) ++out[ob.status];
  return out;
}

std::string to_json(const BuildResult& r) {
  long problems = 0;
  json objects = json::array();
  for (const auto& ob : r.objects) {
    problems += ob.is_problem();
    objects.push_back({{"index", ob.entry->index},
                       {"line", ob.entry->line},
                       {"path", ob.entry->path.string()},
                       {"unit", ob.entry->unit},
                       {"id", ob.id.empty() ? json() : json(ob.id)},
                       {"status", ob.status},
                       {"message", ob.message.empty() ? json() : json(ob.message)},
                       {"seed", ob.seed},
                       {"run_id", ob.run_id >= 0 ? json(ob.run_id) : json()},
                       {"grasps", ob.grasps},
                       {"added", ob.added},
                       {"candidates", ob.candidates},
                       {"time_s", ob.time_s}});
  }
  return json{{"shard_objects", r.objects.size()},
              {"counts", r.counts()},
              {"problems", problems},
              {"grasps_added", r.grasps_added},
              {"objects", objects}}
      .dump();
}

std::string to_json(const MergeResult& m) {
  return json{{"runs_added", m.runs_added},
              {"runs_completed", m.runs_completed},
              {"runs_present", m.runs_present},
              {"runs_unfinished", m.runs_unfinished},
              {"grasps_added", m.grasps_added}}
      .dump();
}

MergeResult merge_database(GraspDatabase& out, const GraspDatabase& in) {
  MergeResult m;
  std::map<std::int64_t, std::int64_t> objects, hands;  // input id → output id
  for (const auto& run : in.runs()) {
    auto obj = objects.find(run.object_id);
    if (obj == objects.end()) {
      const auto rec = in.object(run.object_id);
      if (!rec) throw Error(in.path().string() + ": run " + std::to_string(run.id) +
                            " names object " + std::to_string(run.object_id) + ", not stored");
      obj = objects.emplace(run.object_id, out.upsert_object(*rec)).first;
    }
    auto hd = hands.find(run.hand_id);
    if (hd == hands.end()) {
      const auto rec = in.hand(run.hand_id);
      if (!rec) throw Error(in.path().string() + ": run " + std::to_string(run.id) +
                            " names hand " + std::to_string(run.hand_id) + ", not stored");
      hd = hands.emplace(run.hand_id, out.upsert_hand(*rec)).first;
    }
    RunRequest req;
    req.object_id = obj->second;
    req.hand_id = hd->second;
    req.planner = run.planner;
    req.settings_json = run.settings_json;
    req.seed = run.seed;
    const auto begun = out.begin_run(req);
    if (begun.state == RunState::kFinished) {
      ++m.runs_present;
      continue;
    }
    GraspQuery q;
    q.run_id = run.id;
    auto stored = in.query_grasps(q);
    std::sort(stored.begin(), stored.end(),
              [](const StoredGrasp& a, const StoredGrasp& b) { return a.grasp.id < b.grasp.id; });
    std::vector<grasp::Grasp> gs;
    gs.reserve(stored.size());
    for (auto& sg : stored) gs.push_back(std::move(sg.grasp));
    const auto before = out.run(begun.run.id)->grasp_count;
    if (!gs.empty()) out.add_grasps(begun.run.id, gs);
    m.grasps_added += out.run(begun.run.id)->grasp_count - before;
    if (run.status == "running") {
      ++m.runs_unfinished;
      continue;
    }
    out.finish_run(begun.run.id, run.summary);
    ++(begun.state == RunState::kNew ? m.runs_added : m.runs_completed);
  }
  return m;
}

FileMergeResult merge_database_files(const std::vector<fs::path>& inputs, const fs::path& out) {
  std::error_code ec;
  const bool out_exists = fs::exists(out, ec);
  std::vector<GraspDatabase> in;
  for (const auto& p : inputs) {
    if (p == out || (out_exists && fs::equivalent(p, out, ec))) {
      throw InputError(p.string() + " is both an input and the output (-o); merge into another file");
    }
    in.push_back(GraspDatabase::open(p, OpenMode::kReadOnly));
  }
  auto out_db = GraspDatabase::open(out, OpenMode::kCreate);
  FileMergeResult r;
  for (const auto& d : in) {
    r.per_input.push_back(merge_database(out_db, d));
    r.total += r.per_input.back();
  }
  r.grasps = out_db.count_grasps();
  return r;
}

}  // namespace pickplan::db
