#include "pickplan/motion/benchmark.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"

namespace pickplan::motion {

namespace fs = std::filesystem;

namespace {

/// "NNNN" of a file named sceneNNNN.yaml (digits only), else empty.
std::string scene_file_id(const std::string& name) {
  constexpr std::string_view kPre = "scene", kSuf = ".yaml";
  if (name.size() <= kPre.size() + kSuf.size() || !name.starts_with(kPre) || !name.ends_with(kSuf))
    return {};
  const std::string id = name.substr(kPre.size(), name.size() - kPre.size() - kSuf.size());
  for (char c : id)
    if (c < '0' || c > '9') return {};
  return id;
}

}  // namespace

std::vector<BenchProblem> find_bench_problems(const fs::path& dir, const std::string& robot_name) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir.string() + ": not a folder (give the folder the MBM problems were "
                                    "extracted to, e.g. tar -xjf panda_problems.tar.bz2)");
  std::vector<BenchProblem> out;
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
  for (; it != end; it.increment(ec)) {
    if (ec) break;
    if (it.depth() > 2) {
      it.disable_recursion_pending();
      continue;
    }
    const std::string id = scene_file_id(it->path().filename().string());
    if (id.empty() || !it->is_regular_file(ec)) continue;
    const fs::path req = it->path().parent_path() / ("request" + id + ".yaml");
    if (!fs::is_regular_file(req, ec)) continue;
    BenchProblem p;
    p.scene = it->path().parent_path().filename().string();
    // MBM folders are <scene>_<robot tag>: "box_panda", "box_ur5" (robot "ur5_robotiq85").
    const auto us = p.scene.rfind('_');
    if (us != std::string::npos && us + 1 < p.scene.size() &&
        robot_name.starts_with(p.scene.substr(us + 1))) {
      p.scene.resize(us);
      p.for_robot = true;
    }
    p.id = id;
    p.scene_file = it->path();
    p.request_file = req;
    out.push_back(std::move(p));
  }
  // Folders named for this robot (MBM: box_panda, box_ur5, ...) when there are any.
  if (std::any_of(out.begin(), out.end(), [](const BenchProblem& p) { return p.for_robot; }))
    std::erase_if(out, [](const BenchProblem& p) { return !p.for_robot; });
  if (out.empty())
    throw InputError(dir.string() + ": no problems found (sceneNNNN.yaml with requestNNNN.yaml "
                                    "beside it, up to two folder levels down)");
  std::sort(out.begin(), out.end(), [](const BenchProblem& a, const BenchProblem& b) {
    return std::tie(a.scene, a.id) < std::tie(b.scene, b.id);
  });
  return out;
}

namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Checkers {
  collision::SphereChecker sphere;
  collision::FclChecker fcl;
};

ProblemRecord run_one(const robot::RobotModel& model, Checkers& c, MotionPlanner& planner,
                      bool baseline, const BenchProblem& p, const BenchSettings& s) {
  ProblemRecord rec;
  rec.scene = p.scene;
  rec.id = p.id;
  const collision::Scene scene = collision::load_planning_scene(p.scene_file);
  const auto req = collision::load_motion_plan_request(p.request_file, model);
  const Stopwatch watch;
  if (!baseline) c.sphere.set_scene(scene);
  c.fcl.set_scene(scene);
  rec.setup_s = watch.seconds();
  PlanningContext ctx{&model, baseline ? static_cast<collision::CollisionChecker*>(&c.fcl)
                                       : static_cast<collision::CollisionChecker*>(&c.sphere),
                      baseline ? nullptr : &c.fcl};
  const MotionRequest mr = to_motion_request(req, s.active_joints);
  PlannerSettings ps = s.plan;
  ps.budget_s = std::max(1e-6, s.plan.budget_s - rec.setup_s);
  const MotionResult r = planner.plan(ctx, mr, ps);
  rec.plan_s = watch.seconds();
  rec.status = r.status;
  rec.message = r.message;
  rec.stats = r.stats;
  if (r.status != PlanStatus::kSolved) return rec;
  SimplifySettings ss;
  ss.budget_s = s.simplify_budget_s;
  ss.seed = s.plan.seed;
  ss.resolution = s.plan.resolution;
  ss.certify_edges = s.plan.certify_edges;
  const SimplifyResult sr = planner.simplify(ctx, mr.active_joints, r.path, ss);
  rec.simplify_s = sr.time_s;
  rec.simplify_states = sr.states_checked;
  rec.length_before = sr.length_before;
  rec.length_after = sr.length_after;
  if (s.time_parameterize) {
    TimeParameterizeSettings ts;
    ts.resolution = s.plan.resolution;
    const auto tr = time_parameterize(ctx, mr.active_joints, sr.path, ts);
    rec.time_param_s = tr.time_s;
    rec.duration_s = tr.trajectory.duration();
  }
  if (s.verify_resolution > 0)
    rec.verified = path_is_free(c.fcl, r.path, s.verify_resolution) &&
                   path_is_free(c.fcl, sr.path, s.verify_resolution);
  return rec;
}

BenchRun run_planner(const robot::RobotModel& model, Checkers& c, const std::string& name,
                     bool baseline, const std::vector<const BenchProblem*>& problems,
                     const BenchSettings& s, std::size_t done_before, std::size_t total) {
  BenchRun run;
  auto planner = make_planner(name);
  run.planner = std::string(planner->name());
  for (const BenchProblem* p : problems) {
    run.records.push_back(run_one(model, c, *planner, baseline || s.exact_checker, *p, s));
    if (s.progress) s.progress(done_before + run.records.size(), total);
  }
  std::vector<const ProblemRecord*> all;
  std::map<std::string, std::vector<const ProblemRecord*>> by_scene;
  for (const auto& r : run.records) {
    all.push_back(&r);
    by_scene[r.scene].push_back(&r);
  }
  run.overall = summarize(all);
  for (const auto& [scene, recs] : by_scene) run.scenes[scene] = summarize(recs);
  return run;
}

}  // namespace

BenchSummary summarize(const std::vector<const ProblemRecord*>& records) {
  BenchSummary s;
  s.problems = records.size();
  std::vector<double> plan, simp, total, before, after, setup;
  for (const ProblemRecord* r : records) {
    plan.push_back(r->status == PlanStatus::kSolved ? r->plan_s
                                                    : std::numeric_limits<double>::infinity());
    setup.push_back(r->setup_s);
    if (r->status != PlanStatus::kSolved) continue;
    ++s.solved;
    s.verify_failures += !r->verified;
    s.max_planning_time_s = std::max(s.max_planning_time_s, r->plan_s);
    simp.push_back(r->simplify_s);
    total.push_back(r->plan_s + r->simplify_s + r->time_param_s);
    before.push_back(r->length_before);
    after.push_back(r->length_after);
  }
  s.success_rate = s.problems ? static_cast<double>(s.solved) / s.problems : 0;
  s.median_planning_time_s = quantile(plan, 0.5);
  s.p95_planning_time_s = quantile(plan, 0.95);
  s.median_simplify_time_s = quantile(simp, 0.5);
  s.median_setup_time_s = quantile(setup, 0.5);
  s.median_total_time_s = quantile(total, 0.5);
  s.median_path_length_before = quantile(before, 0.5);
  s.median_path_length_after = quantile(after, 0.5);
  return s;
}

BenchReport run_motion_benchmark(const PlanningRobot& robot,
                                 const std::vector<BenchProblem>& problems,
                                 const BenchSettings& s) {
  const robot::RobotModel& model = robot.model;
  BenchReport rep;
  rep.robot = model.name;
  std::vector<const BenchProblem*> chosen;
  const std::size_t n = problems.size();
  const std::size_t k = s.max_problems == 0 ? n : std::min(n, s.max_problems);
  for (std::size_t i = 0; i < k; ++i) chosen.push_back(&problems[i * n / k]);
  collision::SphereCheckerSettings sphere_settings;
  sphere_settings.grid_cell = s.sphere_grid_cell;
  Checkers c{collision::SphereChecker(model, robot.spheres, collision::Scene{}, robot.acm,
                                      sphere_settings),
             collision::FclChecker(model, robot.links, collision::Scene{})};
  // The exact checker builds its robot geometry (BVHs of the collision meshes) on first use:
  // part of loading the robot, not of the first problem that needs an exact check.
  c.fcl.in_collision(std::vector<double>(static_cast<std::size_t>(model.dof()), 0.0));
  const std::size_t runs = 1 + (s.baseline.empty() ? 0 : 1) + (s.certify ? 1 : 0);
  const std::size_t total = chosen.size() * runs;
  rep.main = run_planner(model, c, s.planner, false, chosen, s, 0, total);
  std::size_t done = chosen.size();
  if (s.certify) {
    BenchSettings cs = s;
    cs.plan.certify_edges = true;
    rep.certified = run_planner(model, c, s.planner, false, chosen, cs, done, total);
    done += chosen.size();
  }
  if (!s.baseline.empty())
    rep.baseline = run_planner(model, c, s.baseline, true, chosen, s, done, total);
  return rep;
}

namespace {

using nlohmann::json;

json summary_json(const BenchSummary& s) {
  return {{"problems", s.problems},
          {"solved", s.solved},
          {"success_rate", s.success_rate},
          {"median_planning_time_s", s.median_planning_time_s},
          {"p95_planning_time_s", s.p95_planning_time_s},
          {"max_planning_time_s", s.max_planning_time_s},
          {"median_setup_time_s", s.median_setup_time_s},
          {"median_simplify_time_s", s.median_simplify_time_s},
          {"median_total_time_s", s.median_total_time_s},
          {"median_path_length_before", s.median_path_length_before},
          {"median_path_length_after", s.median_path_length_after},
          {"verify_failures", s.verify_failures}};
}

json run_json(const BenchRun& r, bool per_problem) {
  json scenes = json::object();
  for (const auto& [name, s] : r.scenes) scenes[name] = summary_json(s);
  json j = {{"planner", r.planner}, {"overall", summary_json(r.overall)}, {"scenes", scenes}};
  if (per_problem) {
    json list = json::array();
    for (const auto& p : r.records)
      list.push_back({{"scene", p.scene},
                      {"id", p.id},
                      {"status", std::string(to_string(p.status))},
                      {"setup_s", p.setup_s},
                      {"planning_time_s", p.plan_s},
                      {"simplify_time_s", p.simplify_s},
                      {"simplify_states_checked", p.simplify_states},
                      {"time_parameterize_s", p.time_param_s},
                      {"path_length_before", p.length_before},
                      {"path_length_after", p.length_after},
                      {"nodes", p.stats.nodes},
                      {"iterations", p.stats.iterations},
                      {"edges_checked", p.stats.edges_checked},
                      {"states_checked", p.stats.states_checked},
                      {"exact_rechecks", p.stats.exact_rechecks},
                      {"edges_certified", p.stats.edges_certified},
                      {"certify_failures", p.stats.certify_failures},
                      {"certify_states", p.stats.certify_states},
                      {"verified", p.verified}});
    j["problems"] = list;
  }
  return j;
}

}  // namespace

std::string to_json(const BenchRun& run, bool per_problem) { return run_json(run, per_problem).dump(); }

std::string to_json(const BenchReport& rep, const BenchSettings& s, bool per_problem) {
  json out = run_json(rep.main, per_problem);
  out["robot"] = rep.robot;
  if (!s.baseline.empty()) {
    out["baseline"] = run_json(rep.baseline, per_problem);
    const double b = rep.baseline.overall.median_planning_time_s;
    const double m = rep.main.overall.median_planning_time_s;
    out["speedup_median"] = m > 0 ? b / m : 0.0;
  }
  if (s.certify) out["certified"] = run_json(rep.certified, per_problem);
  return out.dump();
}

}  // namespace pickplan::motion
