#include "pickplan/grasp/generator.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/validate.hpp"
#include "pickplan/grasp/detail/distinct_index.hpp"
#include "pickplan/grasp/detail/generators.hpp"
#include "pickplan/hand/closing.hpp"

namespace pickplan::grasp {

Vec3 reference_closing(const Vec3& approach) {
  const Vec3 a = approach.normalized();
  const Vec3 ref = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return a.cross(ref).normalized();
}

double roll_for_closing(const Vec3& approach, const Vec3& closing) {
  const Vec3 a = approach.normalized();
  const Vec3 y0 = reference_closing(a);
  const Vec3 y1 = a.cross(y0);
  return std::atan2(closing.dot(y1), closing.dot(y0));
}

Pose candidate_tcp_pose(const GraspCandidate& c, double depth) {
  const Vec3 z = c.approach.normalized();
  const Vec3 y0 = reference_closing(z);
  const Vec3 y = std::cos(c.roll) * y0 + std::sin(c.roll) * z.cross(y0);
  const Vec3 x = y.cross(z);
  Pose p = Pose::Identity();
  p.linear().col(0) = x;
  p.linear().col(1) = y;
  p.linear().col(2) = z;
  p.translation() = c.start_point + depth * z;
  return p;
}

namespace {
geometry::TriangleMesh checked_mesh(geometry::TriangleMesh m) {
  if (m.empty()) throw InputError("object mesh has no triangles");
  if (!m.all_finite()) {
    throw InputError("object mesh has NaN/Inf vertices (fix the file or run pickplan mesh repair)");
  }
  if (!(m.total_area() > 0)) throw InputError("object mesh has no surface area");
  return m;
}
}  // namespace

ObjectContext::ObjectContext(geometry::TriangleMesh m, const Deadline& deadline)
    : mesh(checked_mesh(std::move(m))), bvh(), rays(mesh, deadline) {
  Stopwatch sw;
  const auto check = [&](const char* step) {
    if (deadline.expired()) {
      throw BudgetExceeded(std::string("the budget ran out preparing the object for planning (") +
                           step + "); give a larger --budget");
    }
  };
  check("ray caster");
  bvh = geometry::MeshBvh(mesh, deadline);
  geometry::MeshValidationSettings vs;
  vs.deadline = deadline;
  const auto report = geometry::validate_mesh(mesh, vs);
  check("validation");
  solid = report.solid;
  info = object_frame_info(mesh, solid);
  check("frame");
  open_oriented = !solid && report.finite && report.consistently_oriented &&
                  report.nonmanifold_edges == 0 && report.signed_volume > 0;
  build_s = sw.seconds();
}

void CandidateGenerator::prepare(const ObjectContext& object, const hand::HandModel& hand,
                                 std::uint64_t seed, const Deadline& deadline) {
  seed_ = seed;
  prepared_ = false;
  if (hand.max_aperture <= 0 || !std::isfinite(hand.max_aperture)) {
    throw InputError("hand '" + hand.name + "': max_aperture must be positive for planner '" +
                     name_ + "' (set max_aperture in the hand YAML)");
  }
  do_prepare(object, hand, seed, deadline);
  prepared_ = true;
}

bool CandidateGenerator::next(GraspCandidate& out) {
  if (!prepared_) return false;
  if (!do_next(out)) return false;
  if (!out.approach.allFinite() || out.approach.norm() < 1e-9 || !out.start_point.allFinite() ||
      !std::isfinite(out.roll) || !std::isfinite(out.depth)) {
    throw Error("generator '" + name_ + "' produced a non-finite candidate (a bug)");
  }
  out.approach.normalize();
  return true;
}

namespace detail {

void check_finite(const char* planner, const char* field, double value) {
  if (!std::isfinite(value)) {
    throw InputError(std::string("planner '") + planner + "': setting " + field +
                     " must be a finite number (got " + std::to_string(value) + ")");
  }
}

void check_positive(const char* planner, const char* field, double value) {
  if (!(value > 0) || !std::isfinite(value)) {
    throw InputError(std::string("planner '") + planner + "': setting " + field +
                     " must be a positive number (got " + std::to_string(value) + ")");
  }
}

}  // namespace detail

bool places_by_approach(const hand::HandModel& hand) {
  for (const auto& cj : hand.closing) {
    if (hand.kinematics.joints[hand.kinematics.q_joints[cj.q_index]].type !=
        robot::JointType::kPrismatic)
      return true;
  }
  return false;
}

struct CandidateEvaluator::State {
  const ObjectContext& object;
  const hand::HandModel& hand;
  const PlanSettings& s;
  bool approach = false;
  detail::DistinctIndex index;
  quality::QualityWorkspace ws;
  GraspEvalSettings es;
  std::vector<hand::OpenedHand> opened;  // one per preshape met (kPlace's retreat steps)

  hand::OpenedHand& opened_to(const std::string& preshape) {
    for (auto& o : opened)
      if (o.preshape() == preshape) return o;
    return opened.emplace_back(hand, preshape);
  }
};

CandidateEvaluator::CandidateEvaluator(const ObjectContext& object, const hand::HandModel& hand,
                                       const PlanSettings& s)
    : s_(std::make_unique<State>(State{object, hand, s, false, detail::DistinctIndex(s.distinct),
                                       {}, s.eval, {}})) {
  if (!s.preshape.empty()) (void)hand.preshape(s.preshape);  // unknown → InputError up front
  s_->approach = s.placement == PlanSettings::Placement::kApproach ||
                 (s.placement == PlanSettings::Placement::kAuto && places_by_approach(hand));
}

CandidateEvaluator::~CandidateEvaluator() = default;
CandidateEvaluator::CandidateEvaluator(CandidateEvaluator&&) noexcept = default;

CandidateEvaluator::Outcome CandidateEvaluator::evaluate(GraspCandidate c, const Deadline& deadline,
                                                         Grasp& g, Pose& pose) {
  const ObjectContext& object = s_->object;
  const hand::HandModel& hand = s_->hand;
  const PlanSettings& s = s_->s;
  const bool approach = s_->approach;
  detail::DistinctIndex& index = s_->index;
  quality::QualityWorkspace& ws = s_->ws;
  GraspEvalSettings& es = s_->es;
  if (!s.preshape.empty()) c.preshape = s.preshape;
  if (c.preshape.empty()) c.preshape = hand.default_preshape;
  es.closing.preshape = c.preshape;
  // candidate → pose → evaluate: the one place that places the hand. Slide the opened hand
  // back along the approach until it no longer intersects the object.
  hand::ClosingResult closing;
  pose = Pose::Identity();
  bool placed = false;
  const std::vector<double>& open_q = hand.preshape(c.preshape);
  auto blocked = [&](const Pose& p) { return s.hand_blocked && s.hand_blocked(p, open_q); };
  for (int k = 1; approach && k <= 2 && !placed; ++k) {
    closing = hand::approach_and_close(hand, object.mesh, object.bvh,
                                       candidate_tcp_pose(c, c.depth - k * s.approach_standoff),
                                       es.closing, es.approach_settings);
    placed = !closing.collision && !blocked(closing.tcp);
    pose = closing.tcp;
  }
  hand::OpenedHand* opened = approach ? nullptr : &s_->opened_to(c.preshape);
  const Pose turned = candidate_tcp_pose(c, 0);  // the orientation of every step
  const Vec3 z = turned.linear().col(2);
  for (double back = 0; !approach && back <= s.max_retreat + 1e-12; back += s.retreat_step) {
    pose = turned;  // candidate_tcp_pose(c, c.depth - back)
    pose.translation() = c.start_point + (c.depth - back) * z;
    if (blocked(pose)) continue;
    // Most steps of a candidate that collides collide: test that before closing there.
    if (opened->collides(object.mesh, object.bvh, pose)) {
      if (deadline.expired()) break;
      continue;
    }
    closing = opened->close(object.mesh, object.bvh, pose, es.closing);
    if (!closing.collision) {
      placed = true;
      break;
    }
    if (deadline.expired()) break;
  }
  if (!placed) return Outcome::kCollision;
  if (closing.status != Status::kOk) return Outcome::kMissed;
  GraspEvaluation e = score_closing(hand, object.info, std::move(closing), es, ws, false);
  if (!e.valid) return Outcome::kNotForceClosure;
  // Force closure decided cheaply; ε only for a grasp that is kept.
  if (index.is_new(pose)) e = score_closing(hand, object.info, std::move(e.closing), es, ws, true);
  if (!index.is_new(pose) || !e.valid) return Outcome::kDuplicate;
  index.insert(pose);
  g = Grasp{};
  g.hand = hand.name;
  g.grasp_type = c.grasp_type;
  g.start_point = c.start_point;
  g.approach = c.approach;
  g.roll = c.roll;
  g.preshape = c.preshape;
  g.preshape_q = hand.preshape(c.preshape);
  g.final_q = e.closing.q;
  g.pose = pose;
  g.contacts = e.closing.contacts;
  g.quality.force_closure = true;
  g.quality.epsilon = e.quality.epsilon;
  g.quality.norm = s.eval.norm == quality::QualityNorm::kL1 ? "L1" : "Linf";
  g.quality.volume = e.volume;
  return Outcome::kKept;
}

PlanResult plan_grasps(CandidateGenerator& gen, const ObjectContext& object,
                       const hand::HandModel& hand, const PlanSettings& s) {
  if (s.n <= 0) {
    throw InputError("--n " + std::to_string(s.n) +
                     ": the number of grasps to find must be at least 1");
  }
  if (!(s.budget_s > 0)) {
    throw InputError("--budget: the budget must be a positive number of seconds");
  }
  if (s.max_candidates <= 0) throw InputError("max_candidates must be at least 1");
  if (!(s.retreat_step > 0) || !(s.max_retreat >= 0)) {
    throw InputError("retreat_step must be > 0 and max_retreat >= 0");
  }
  const Deadline deadline(s.budget_s);
  PlanResult r;
  r.planner = gen.name();
  r.hand = hand.name;
  r.seed = s.seed;
  if (!s.preshape.empty()) (void)hand.preshape(s.preshape);  // unknown → InputError up front
  gen.set_closing_preshape(s.preshape);
  gen.prepare(object, hand, s.seed, deadline);
  r.prepare_s = deadline.elapsed_s();
  r.settings_json = gen.settings_json();
  r.stats_json = gen.stats_json();

  CandidateEvaluator evaluator(object, hand, s);
  GraspCandidate c;
  r.status = Status::kNoResult;
  double next_progress = s.progress_interval_s;
  while (true) {
    if (deadline.expired()) {
      r.status = Status::kTimeout;
      break;
    }
    if (r.candidates >= s.max_candidates) break;
    if (s.max_not_accepted >= 0 && r.not_accepted >= s.max_not_accepted) break;
    if (!gen.next(c)) break;
    const long index_of_candidate = r.candidates++;
    CandidateRecord rec;
    rec.candidate = c;
    if (!s.preshape.empty()) rec.candidate.preshape = s.preshape;
    if (rec.candidate.preshape.empty()) rec.candidate.preshape = hand.default_preshape;
    Grasp g;
    const auto outcome = evaluator.evaluate(c, deadline, g, rec.pose);
    rec.collision_rejected = outcome == CandidateEvaluator::Outcome::kCollision;
    rec.force_closure = outcome == CandidateEvaluator::Outcome::kDuplicate ||
                        outcome == CandidateEvaluator::Outcome::kKept;
    rec.distinct = outcome == CandidateEvaluator::Outcome::kKept;
    r.collision_rejected += rec.collision_rejected;
    r.missed += outcome == CandidateEvaluator::Outcome::kMissed;
    r.force_closure += rec.force_closure;
    if (rec.distinct) {
      g.planner = gen.name();
      g.planner_settings = r.settings_json;
      g.seed = s.seed;
      g.candidate_index = static_cast<int>(index_of_candidate);
      if (s.accept && !s.accept(g)) {
        rec.distinct = false;
        ++r.not_accepted;
      } else {
        if (s.on_grasp) s.on_grasp(g);
        r.grasps.push_back(std::move(g));
      }
    }
    if (s.record_candidates) r.records.push_back(std::move(rec));
    if (s.progress && deadline.elapsed_s() >= next_progress) {
      s.progress(r.candidates, static_cast<long>(r.grasps.size()), deadline.elapsed_s());
      next_progress = deadline.elapsed_s() + s.progress_interval_s;
    }
    if (static_cast<long>(r.grasps.size()) >= s.n) {
      r.status = Status::kOk;
      break;
    }
  }
  r.distinct_fc = static_cast<long>(r.grasps.size());
  rank_grasps(r.grasps, object.info.center_of_mass, s.rank);
  r.fc_ratio = r.candidates > 0 ? static_cast<double>(r.force_closure) / r.candidates : 0.0;
  r.time_s = deadline.elapsed_s();
  r.stats_json = gen.stats_json();  // again: generators may count what happened during the run
  return r;
}

PlanResult plan_grasps(const std::string& planner, const ObjectContext& object,
                       const hand::HandModel& hand, const PlanSettings& settings) {
  auto gen = make_generator(planner);
  return plan_grasps(*gen, object, hand, settings);
}

}  // namespace pickplan::grasp
