// End-to-end grasp planning on the shared objects (issue 4): for each object × hand × planner
// one run of plan_grasps (stop at 100 distinct force-closure grasps or the budget), printed as
// a table in the form of Przybylski et al.'s: candidates, % force closure, median ε, time,
// distinct force-closure grasps per second; then medial / medial-grid vs surface-normal side by
// side with the floors checked.
//   ./build/release/bench/bench_grasps                 (table only)
//   PICKPLAN_BENCH_BUDGET=1 PICKPLAN_BENCH_N=100 ./build/release/bench/bench_grasps
//   ./build/release/bench/bench_grasps --benchmark_filter=.   (also the Google Benchmark entry)
//   PICKPLAN_BENCH_OBJECTS=Ycb,bunny PICKPLAN_BENCH_HANDS=franka_hand
//   PICKPLAN_BENCH_PLANNERS=surface-normal,medial-grid ./build/release/bench/bench_grasps (subsets)
//   PICKPLAN_BENCH_VERBOSE=1 (generator stats: the medial pre-checks' failure counts),
//   PICKPLAN_BENCH_DIAG=1 (why candidates fail, per grasp type), with PICKPLAN_BENCH_CONTACTS=N
//   also the contacts of the first N failed candidates per run and why they are not FC; with a
//   medial planner and an articulated hand also how its closing prediction agrees with the
//   driver per grasp type, and PICKPLAN_BENCH_MISPREDICTED=N: the driver's and the predicted
//   contacts of the first N candidates that closed to FC against a failing prediction
// Object scale: YCB in metres as shipped; 3DBenchy in millimetres (its 3MF unit); the CGAL
// parts (about unit size) and the bunny scaled so that their largest extent is 6 cm (a part for an
// 8 cm parallel jaw).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/closing_prediction.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/closing.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace {

using namespace pickplan;
namespace fs = std::filesystem;

constexpr double kPartSize = 0.06;  // m: largest extent of the normalised parts

struct Object {
  std::string name;
  fs::path file;
  bool normalise = false;  // scale so the largest extent is kPartSize
};

std::vector<Object> objects() {
  const fs::path root = fs::path(PICKPLAN_SHARED_DATA) / "objects";
  std::vector<Object> out;
  if (!fs::is_directory(root)) return out;
  std::vector<fs::path> ycb;
  for (const auto& e : fs::directory_iterator(root / "ycb")) ycb.push_back(e.path());
  std::sort(ycb.begin(), ycb.end());
  for (const auto& d : ycb)
    out.push_back({d.filename().string(), d / "textured_simple_reoriented.obj", false});
  std::vector<fs::path> cgal;
  for (const auto& e : fs::directory_iterator(root / "cgal")) cgal.push_back(e.path());
  std::sort(cgal.begin(), cgal.end());
  for (const auto& f : cgal) out.push_back({"cgal/" + f.stem().string(), f, true});
  out.push_back({"bunny", root / "bunny/bunny.obj", true});
  out.push_back({"3DBenchy", root / "benchy/3DBenchy.3mf", false});
  const char* only = std::getenv("PICKPLAN_BENCH_OBJECTS");  // comma-separated substrings
  if (only != nullptr && *only != 0) {
    std::vector<Object> kept;
    for (auto& o : out) {
      std::string list = only;
      std::size_t pos = 0;
      while (pos <= list.size()) {
        const std::size_t end = std::min(list.find(',', pos), list.size());
        if (end > pos && o.name.find(list.substr(pos, end - pos)) != std::string::npos) {
          kept.push_back(o);
          break;
        }
        pos = end + 1;
      }
    }
    out = kept;
  }
  return out;
}

geometry::TriangleMesh load(const Object& o) {
  auto mesh = geometry::load_mesh(o.file).mesh;
  if (o.normalise) {
    const double ext = mesh.bounds().extent().maxCoeff();
    mesh = mesh.scaled(kPartSize / ext);
  }
  return mesh;
}

double env_or(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != 0 ? std::atof(v) : fallback;
}

void BM_PlanMustard(benchmark::State& st, const char* planner) {
  const fs::path file = fs::path(PICKPLAN_SHARED_DATA) /
                        "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj";
  if (!fs::exists(file)) {
    st.SkipWithError("shared data missing");
    return;
  }
  static const grasp::ObjectContext ctx(geometry::load_mesh(file).mesh);
  const auto h = hand::load_hand_by_name("franka_hand");
  grasp::PlanSettings s;
  s.n = 100;
  s.budget_s = 1;
  std::uint64_t seed = 1;
  for (auto _ : st) {
    s.seed = seed++;
    const auto r = grasp::plan_grasps(planner, ctx, h, s);
    benchmark::DoNotOptimize(r.distinct_fc);
  }
}
BENCHMARK_CAPTURE(BM_PlanMustard, surface_normal, "surface-normal")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanMustard, antipodal, "antipodal")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanMustard, medial, "medial")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanMustard, medial_grid, "medial-grid")->Unit(benchmark::kMillisecond);

struct Row {
  bool ok = false;
  std::string error;
  grasp::PlanResult r;
  double median_eps = 0;
};

// PICKPLAN_BENCH_DIAG: why candidates fail, per grasp type (the generators' site kinds):
// collision-rejected, missed (fewer than two fingers touch), closed but not force closure, and
// the mean retreat (how far the driver slid the hand back from the candidate's TCP).
void print_diagnosis(const grasp::PlanResult& r) {
  struct Count {
    long n = 0, coll = 0, miss = 0, fc = 0;
    double retreat = 0;
  };
  std::map<std::string, Count> by;
  for (const auto& rec : r.records) {
    auto& c = by[rec.candidate.grasp_type];
    ++c.n;
    const auto p0 = grasp::candidate_tcp_pose(rec.candidate, rec.candidate.depth);
    c.retreat += (rec.pose.translation() - p0.translation()).dot(-rec.candidate.approach);
    if (rec.collision_rejected)
      ++c.coll;
    else if (rec.force_closure)
      ++c.fc;
  }
  long missed_total = r.missed;  // not split per type in the records: printed in total
  for (const auto& [type, c] : by) {
    const long closed = c.n - c.coll - c.fc;
    std::printf(
        "    %-18s n %5ld  coll %5.1f%%  FC %5.1f%%  placed-not-FC %5.1f%%  retreat %.1f mm\n",
        type.c_str(), c.n, 100.0 * c.coll / c.n, 100.0 * c.fc / c.n, 100.0 * closed / c.n,
        1000 * c.retreat / c.n);
  }
  std::printf("    missed (of placed-not-FC, all types): %ld\n", missed_total);
}

// PICKPLAN_BENCH_CONTACTS=N: for the first N candidates of a run that were placed but did not
// close to force closure, the closing again (approach_and_close from where the driver started
// it; deterministic, so the same contacts) and its contacts: link, point and inward normal in
// the TCP frame (x, y = closing, z = approach), and why the set is not force closure: fewer
// than two fingers touching ("missed"), or still not FC with μ = 1 and 10 ("friction" when μ = 1
// or 10 suffices: the normals oppose too little; "geometry" when not even μ = 10 holds: the
// contacts lie on one side or on a line).
// The driver's approach and closing of candidate c again, as the planner ran it: from one
// standoff behind the candidate, or from two when the first start stands in collision.
hand::ClosingResult reclose(const grasp::ObjectContext& obj, const hand::HandModel& h,
                            const grasp::PlanSettings& s, const grasp::GraspEvalSettings& es,
                            const grasp::GraspCandidate& c, bool report) {
  hand::ClosingResult cl;
  for (int k = 1; k <= 2; ++k) {
    cl = hand::approach_and_close(h, obj.mesh, obj.bvh,
                                  grasp::candidate_tcp_pose(c, c.depth - k * s.approach_standoff),
                                  es.closing, es.approach_settings);
    if (!cl.collision) break;
    if (report)
      std::printf("    (start %d stands in collision: link %s)\n", k, cl.collision_link.c_str());
  }
  return cl;
}

void print_failed_contacts(const grasp::PlanResult& r, const grasp::ObjectContext& obj,
                           const hand::HandModel& h, const grasp::PlanSettings& s, long limit) {
  long shown = 0;
  quality::QualityWorkspace ws;
  for (std::size_t i = 0; i < r.records.size() && shown < limit; ++i) {
    const auto& rec = r.records[i];
    if (rec.collision_rejected || rec.force_closure) continue;
    grasp::GraspEvalSettings es = s.eval;
    es.closing.preshape = rec.candidate.preshape;
    const hand::ClosingResult cl = reclose(obj, h, s, es, rec.candidate, true);
    ++shown;
    const auto& c = rec.candidate;
    const hand::Pose inv = cl.tcp.inverse();
    std::string why;
    if (cl.status != Status::kOk) {
      why = "missed (fewer than two fingers touch)";
    } else {
      auto fc_with = [&](double mu) {
        grasp::GraspEvalSettings e2 = es;
        e2.friction = mu;
        return grasp::score_closing(h, obj.info, cl, e2, ws, false).quality.force_closure;
      };
      why = fc_with(h.friction) ? "force closure now (?)"
            : fc_with(1.0)      ? "friction: FC with mu = 1"
            : fc_with(10.0)     ? "friction: FC only with mu = 10"
                                : "geometry: not FC even with mu = 10";
    }
    std::printf(
        "    failed #%ld %s site (%.1f %.1f %.1f) mm, approach (%.2f %.2f %.2f), roll %.0f deg, "
        "depth %.1f mm, approach travel %.1f mm, retries %d: %s\n",
        static_cast<long>(i), c.grasp_type.c_str(), 1000 * c.start_point.x(),
        1000 * c.start_point.y(), 1000 * c.start_point.z(), c.approach.x(), c.approach.y(),
        c.approach.z(), c.roll * 180 / M_PI, 1000 * c.depth, 1000 * cl.approach_travel, cl.retries,
        why.c_str());
    for (const auto& ct : cl.contacts) {
      const hand::Vec3 p = inv * ct.point, n = inv.linear() * ct.normal;
      std::printf("      %-12s p (%6.1f %6.1f %6.1f) mm  n (%5.2f %5.2f %5.2f)%s\n",
                  ct.link >= 0 ? h.kinematics.links[ct.link].name.c_str() : "?", 1000 * p.x(),
                  1000 * p.y(), 1000 * p.z(), n.x(), n.y(), n.z(), ct.soft ? " soft" : "");
    }
    // The medial planners' prediction for the same candidate (articulated hands), in the frame
    // of the predicted TCP.
    const auto pr = grasp::predict_articulated_closing(obj, h, c.preshape, c);
    if (pr.modelled && r.planner.rfind("medial", 0) == 0) {
      static const char* kFail[] = {"FC", "approach misses", "< 2 fingers", "not FC"};
      const hand::Pose pinv = grasp::candidate_tcp_pose(c, pr.depth).inverse();
      std::printf("      predicted: depth %.1f mm, %s\n", 1000 * pr.depth,
                  kFail[static_cast<int>(pr.fail)]);
      for (const auto& ct : pr.contacts) {
        const hand::Vec3 p = pinv * ct.point, n = pinv.linear() * ct.normal;
        std::printf("      %-12s p (%6.1f %6.1f %6.1f) mm  n (%5.2f %5.2f %5.2f)%s\n", "(pred)",
                    1000 * p.x(), 1000 * p.y(), 1000 * p.z(), n.x(), n.y(), n.z(),
                    ct.model == quality::ContactModel::kSoftFinger ? " soft" : "");
      }
    }
  }
}

// PICKPLAN_BENCH_DIAG with a medial planner and an articulated hand: how the prediction for
// each candidate (grasp::predict_articulated_closing, the candidate's own roll) agrees
// with the driver's outcome: predicted FC / not, closed to FC / not (collision-rejected ones
// count as not FC), per grasp type.
void print_prediction_agreement(const grasp::PlanResult& r, const grasp::ObjectContext& obj,
                                const hand::HandModel& h, const grasp::PlanSettings& s) {
  if (r.planner.rfind("medial", 0) != 0) return;
  const std::string& preshape = s.preshape;
  const long show = static_cast<long>(env_or("PICKPLAN_BENCH_MISPREDICTED", 0));
  long shown = 0;
  std::map<std::string, std::array<long, 4>>
      by;  // pred FC & FC, pred FC & not, not & FC, not & not
  for (const auto& rec : r.records) {
    const auto pr = grasp::predict_articulated_closing(
        obj, h, preshape.empty() ? rec.candidate.preshape : preshape, rec.candidate);
    if (!pr.modelled) return;
    const bool p = pr.fail == grasp::PredictedClosing::Fail::kNone;
    ++by[rec.candidate.grasp_type][(p ? 0 : 2) + (rec.force_closure ? 0 : 1)];
    if (!p && rec.force_closure && shown++ < show) {
      grasp::GraspEvalSettings es = s.eval;
      es.closing.preshape = preshape.empty() ? rec.candidate.preshape : preshape;
      const hand::ClosingResult cl = reclose(obj, h, s, es, rec.candidate, false);
      const hand::Pose inv = cl.tcp.inverse();
      std::printf("    mispredicted (FC, predicted %d) %s travel %.1f mm\n",
                  static_cast<int>(pr.fail), rec.candidate.grasp_type.c_str(),
                  1000 * cl.approach_travel);
      for (const auto& ct : cl.contacts) {
        const hand::Vec3 q = inv * ct.point, n = inv.linear() * ct.normal;
        std::printf("      %-12s p (%6.1f %6.1f %6.1f) mm  n (%5.2f %5.2f %5.2f)%s\n",
                    ct.link >= 0 ? h.kinematics.links[ct.link].name.c_str() : "?", 1000 * q.x(),
                    1000 * q.y(), 1000 * q.z(), n.x(), n.y(), n.z(), ct.soft ? " soft" : "");
      }
      const hand::Pose pinv = grasp::candidate_tcp_pose(rec.candidate, pr.depth).inverse();
      std::printf("      predicted depth %.1f mm\n", 1000 * pr.depth);
      for (const auto& ct : pr.contacts) {
        const hand::Vec3 q = pinv * ct.point, n = pinv.linear() * ct.normal;
        std::printf("      %-12s p (%6.1f %6.1f %6.1f) mm  n (%5.2f %5.2f %5.2f)%s\n", "(pred)",
                    1000 * q.x(), 1000 * q.y(), 1000 * q.z(), n.x(), n.y(), n.z(),
                    ct.model == quality::ContactModel::kSoftFinger ? " soft" : "");
      }
    }
  }
  for (const auto& [type, c] : by) {
    std::printf(
        "    prediction %-18s predicted FC: %ld FC / %ld not;  predicted not: %ld FC / %ld not\n",
        type.c_str(), c[0], c[1], c[2], c[3]);
  }
}

void print_table() {
  const int n = static_cast<int>(env_or("PICKPLAN_BENCH_N", 100));
  const double budget = env_or("PICKPLAN_BENCH_BUDGET", 1.0);
  // Parallel jaws place the hand at each candidate; the articulated hands approach from
  // 15 cm behind it (PlanSettings::Placement::kAuto) with a power preshape.
  const std::vector<std::pair<std::string, std::string>> hand_preshapes = {
      {"franka_hand", ""},
      {"robotiq_2f85", ""},
      {"barrett_bh8", "power_cylindrical"},
      // power_cylindrical: on the medial planners 12 of 18 objects reach a higher FC % with
      // it than with power_spherical (docs/BENCHMARKS.md, "Articulated hands").
      {"armar_hand", "power_cylindrical"}};
  std::vector<std::string> hands;
  for (const auto& [hn, pre] : hand_preshapes) {
    const char* only = std::getenv("PICKPLAN_BENCH_HANDS");  // e.g. "barrett_bh8,armar_hand"
    if (only == nullptr || std::string(only).find(hn) != std::string::npos) hands.push_back(hn);
  }
  std::vector<std::string> planners;
  for (const auto& p : grasp::generator_names()) {
    const char* only = std::getenv("PICKPLAN_BENCH_PLANNERS");  // e.g. "primitives,antipodal"
    if (only == nullptr || *only == 0 ||
        (std::string(",") + only + ",").find("," + p + ",") != std::string::npos)
      planners.push_back(p);
  }
  const auto objs = objects();
  if (objs.empty()) {
    std::printf("shared data missing at %s: no table\n", PICKPLAN_SHARED_DATA);
    return;
  }
  std::printf(
      "\nGrasp planning: stop at %d distinct force-closure grasps or %.2f s (preparation "
      "included, one core, seed 1)\n",
      n, budget);
  std::printf("%-26s %-13s %-15s %8s %6s %6s %7s %9s %8s %9s %8s %s\n", "object", "hand", "planner",
              "cand", "coll%", "miss%", "FC %", "med eps", "time s", "dFC/s", "dFC", "status");
  std::map<std::string, std::map<std::string, Row>> rows;  // object|hand → planner → row
  int floor_fail = 0;
  for (const auto& o : objs) {
    std::unique_ptr<grasp::ObjectContext> ctx;
    try {
      ctx = std::make_unique<grasp::ObjectContext>(load(o));
    } catch (const Error& e) {
      std::printf("%-26s load failed: %s\n", o.name.c_str(), e.what());
      continue;
    }
    for (const auto& hn : hands) {
      const auto h = hand::load_hand_by_name(hn);
      for (const auto& p : planners) {
        Row row;
        grasp::PlanSettings s;
        s.n = n;
        s.budget_s = budget;
        s.seed = 1;
        for (const auto& [name, pre] : hand_preshapes) {
          if (name == hn) s.preshape = pre;
        }
        // Articulated hands: this preshape instead (e.g. power_spherical, precision_pinch), or
        // `own`: each candidate's own (the primitives planner's per-primitive choice).
        if (const char* ps = std::getenv("PICKPLAN_BENCH_PRESHAPE");
            ps != nullptr && !s.preshape.empty())
          s.preshape = std::string(ps) == "own" ? "" : ps;
        const bool diag = std::getenv("PICKPLAN_BENCH_DIAG") != nullptr;
        s.record_candidates = diag;
        try {
          row.r = grasp::plan_grasps(p, *ctx, h, s);
          row.ok = true;
          std::vector<double> eps;
          for (const auto& g : row.r.grasps) eps.push_back(g.quality.epsilon);
          if (!eps.empty()) {
            std::nth_element(eps.begin(), eps.begin() + eps.size() / 2, eps.end());
            row.median_eps = eps[eps.size() / 2];
          }
          const double cand = std::max<double>(1, row.r.candidates);
          std::printf("%-26s %-13s %-15s %8ld %6.1f %6.1f %7.1f %9.4f %8.3f %9.0f %8ld %s\n",
                      o.name.c_str(), hn.c_str(), p.c_str(), row.r.candidates,
                      100 * row.r.collision_rejected / cand, 100 * row.r.missed / cand,
                      100 * row.r.fc_ratio, row.median_eps, row.r.time_s,
                      row.r.time_s > 0 ? row.r.distinct_fc / row.r.time_s : 0.0, row.r.distinct_fc,
                      std::string(to_string(row.r.status)).c_str());
          if (std::getenv("PICKPLAN_BENCH_VERBOSE") != nullptr)
            std::printf("    prepare %.3f s, %s\n", row.r.prepare_s, row.r.stats_json.c_str());
          if (diag) print_diagnosis(row.r);
          if (diag) print_prediction_agreement(row.r, *ctx, h, s);
          if (diag && env_or("PICKPLAN_BENCH_CONTACTS", 0) > 0)
            print_failed_contacts(row.r, *ctx, h, s,
                                  static_cast<long>(env_or("PICKPLAN_BENCH_CONTACTS", 0)));
        } catch (const InputError& e) {
          row.error = e.what();
          std::printf("%-26s %-13s %-15s n/a: %.60s\n", o.name.c_str(), hn.c_str(), p.c_str(),
                      e.what());
        }
        rows[o.name + "|" + hn][p] = std::move(row);
      }
    }
  }
  std::printf(
      "\nMedial planners vs surface-normal (FC %%; floors: medial-family >= 80%% and >= "
      "surface-normal; >= %d distinct FC within 0.1 s parallel jaw, 0.3 s Barrett, 0.5 s "
      "five-finger)\n",
      n);
  std::printf("%-26s %-13s %8s %8s %8s %8s %8s  %-10s %-10s %s\n", "object", "hand", "surf-n",
              "antipod", "prims", "medial", "m-grid", "best", "t100 best", "floors");
  for (const auto& [key, by] : rows) {
    const auto bar = key.find('|');
    auto pct = [&](const std::string& p) {
      const auto it = by.find(p);
      return it != by.end() && it->second.ok ? 100 * it->second.r.fc_ratio : -1.0;
    };
    const double sn = pct("surface-normal"), an = pct("antipodal"), me = pct("medial"),
                 mg = pct("medial-grid");
    const double pr = pct("primitives");
    const std::string best = mg >= me ? "medial-grid" : "medial";
    const auto bit = by.find(best);
    const bool best_ok = bit != by.end() && bit->second.ok;
    // The FC floor applies to the parallel jaws and the 3-finger hand (issue 4), not the
    // five-finger hand.
    const bool fc_floor = key.substr(bar + 1) != "armar_hand";
    const bool fc_ok = !fc_floor || (std::max(me, mg) >= 80 && std::max(me, mg) >= sn);
    // fastest planner to n distinct FC grasps
    double t_best = 1e9;
    std::string fastest = "-";
    for (const auto& [p, row] : by) {
      if (row.ok && row.r.distinct_fc >= n && row.r.time_s < t_best) {
        t_best = row.r.time_s;
        fastest = p;
      }
    }
    const std::string hand_name = key.substr(bar + 1);
    const double t_floor = hand_name == "barrett_bh8" ? 0.3 : hand_name == "armar_hand" ? 0.5 : 0.1;
    const bool speed_ok = t_best <= t_floor;
    floor_fail += !(fc_ok && speed_ok);
    auto cell = [](double v) {
      static char buf[8][16];
      static int k = 0;
      char* b = buf[k++ & 7];
      if (v < 0)
        std::snprintf(b, 16, "%8s", "n/a");
      else
        std::snprintf(b, 16, "%8.1f", v);
      return b;
    };
    std::printf("%-26s %-13s %s %s %s %s %s  %-10s %5.3f %-10s %s%s\n", key.substr(0, bar).c_str(),
                key.substr(bar + 1).c_str(), cell(sn), cell(an), cell(pr), cell(me), cell(mg),
                best_ok ? best.c_str() : "n/a", t_best < 1e9 ? t_best : -1.0, fastest.c_str(),
                !fc_floor ? "FC -"
                : fc_ok   ? "FC ok"
                          : "FC FAIL",
                speed_ok ? ", time ok" : ", time FAIL");
  }
  std::printf("rows failing a floor: %d\n", floor_fail);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  bool run_benchmarks = false;
  for (int i = 1; i < argc; ++i) run_benchmarks |= std::strstr(argv[i], "--benchmark") != nullptr;
  if (run_benchmarks) benchmark::RunSpecifiedBenchmarks();
  print_table();
  benchmark::Shutdown();
  return 0;
}
