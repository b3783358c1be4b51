#pragma once
// Grasp candidate generators and the common planning driver.
//
// A generator proposes candidates in the OBJECT frame: a grasp type, a start point, an approach
// direction (unit, from the hand toward the object), a roll about it and a preshape. The driver
// (plan_grasps) turns each candidate into a TCP pose (candidate_tcp_pose, then slides the opened
// hand back along the approach until it is collision-free), closes the hand and scores the
// contacts (evaluate_grasp), and keeps the distinct force-closure grasps (1 cm / 15°, found with
// a spatial hash). It stops after N distinct force-closure grasps, when the generator runs dry,
// or when the wall-clock budget ends. Every generator is seeded and the seed is recorded.
//
// Plug-in point (DESIGN.md habit 4): CandidateGenerator::prepare/next are non-virtual and check
// their inputs; subclasses implement do_prepare/do_next. Generators are made by name from one
// registry (make_generator, generator_names; the built-in ones listed in
// generator_registry.cpp), each with its typed settings (generator_settings.hpp).
#include <any>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/raycaster.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/grasp/grasp.hpp"

namespace pickplan::grasp {

/// One proposal. The TCP starts at start_point + depth · approach (depth > 0: past the start
/// point, into the object), z axis = approach, closing (y) axis set by roll
/// (see candidate_tcp_pose).
struct GraspCandidate {
  std::string grasp_type = "power_parallel";
  Vec3 start_point = Vec3::Zero();
  Vec3 approach = Vec3::UnitZ();
  double roll = 0;
  std::string preshape;  ///< empty: the hand's default preshape (HandModel::default_preshape)
  double depth = 0;
};

/// The closing direction at roll 0 for an approach direction: a fixed unit vector
/// perpendicular to it (approach × x, or approach × y when approach is near x).
Vec3 reference_closing(const Vec3& approach);
/// The roll that turns the closing (y) axis to `closing` projected onto the plane normal to
/// `approach`.
double roll_for_closing(const Vec3& approach, const Vec3& closing);
/// TCP pose of a candidate with the TCP `depth` past start_point along the approach:
/// z = approach, y = reference_closing rotated by roll about z, x = y × z.
Pose candidate_tcp_pose(const GraspCandidate& c, double depth);

/// What generators see of the object. Build once per object (BVH, ray caster, validation).
struct ObjectContext {
  /// Throws BudgetExceeded when `deadline` has passed after one of the build's steps (ray
  /// caster, BVH, validation, frame): the build overruns it by at most one step.
  explicit ObjectContext(geometry::TriangleMesh mesh, const Deadline& deadline = Deadline());
  geometry::TriangleMesh mesh;
  geometry::MeshBvh bvh;
  geometry::RayCaster rays;
  ObjectFrameInfo info;
  bool solid = false;  ///< watertight, consistently oriented, positive volume
  /// Not solid, but an open surface the medial planners can still use: finite, consistently
  /// oriented, no non-manifold edges, positive signed volume (outward; the holes are small
  /// against the whole). See docs/planners.md, "Open meshes".
  bool open_oriented = false;
  double build_s = 0;  ///< time to build the BVH, ray caster and validation
};

class CandidateGenerator {
 public:
  virtual ~CandidateGenerator() = default;
  const std::string& name() const { return name_; }
  /// Prepares for an object and a hand (e.g. computes medial balls) within `deadline`.
  /// Throws InputError when the generator cannot work on the object (e.g. medial planners on
  /// a non-watertight mesh) or the hand.
  void prepare(const ObjectContext& object, const hand::HandModel& hand, std::uint64_t seed,
               const Deadline& deadline);
  /// Writes the next candidate; false when the generator has no more (or was not prepared).
  bool next(GraspCandidate& out);
  std::uint64_t seed() const { return seed_; }
  /// The generator's settings as JSON text (recorded with every grasp).
  virtual std::string settings_json() const = 0;
  /// Statistics of the preparation step (e.g. "balls": 812) as JSON text.
  virtual std::string stats_json() const { return "{}"; }
  /// The preshape every candidate will be closed from when the caller forces one
  /// (PlanSettings::preshape, set by plan_grasps before prepare); empty: the candidates' own.
  /// Generators that predict the closing (the medial pre-checks) use it.
  void set_closing_preshape(std::string preshape) { closing_preshape_ = std::move(preshape); }
  const std::string& closing_preshape() const { return closing_preshape_; }

 protected:
  explicit CandidateGenerator(std::string name) : name_(std::move(name)) {}
  virtual void do_prepare(const ObjectContext& object, const hand::HandModel& hand,
                          std::uint64_t seed, const Deadline& deadline) = 0;
  virtual bool do_next(GraspCandidate& out) = 0;

 private:
  std::string name_;
  std::string closing_preshape_;
  std::uint64_t seed_ = 0;
  bool prepared_ = false;
};

/// Makes a generator from its settings: an empty std::any gives the defaults, otherwise it holds
/// the settings struct the generator takes (e.g. MedialSettings for "medial"); settings of
/// another type give nullptr (make_generator turns that into an InputError).
using GeneratorFactory = std::function<std::unique_ptr<CandidateGenerator>(const std::any&)>;

/// The factory of generator type G: G has a `Settings` type and a constructor from it.
template <class G>
GeneratorFactory generator_factory() {
  return [](const std::any& settings) -> std::unique_ptr<CandidateGenerator> {
    if (!settings.has_value()) return std::make_unique<G>(typename G::Settings{});
    const auto* s = std::any_cast<typename G::Settings>(&settings);
    return s != nullptr ? std::make_unique<G>(*s) : nullptr;
  };
}

/// Adds a generator to the registry (after the built-in ones, in the order added). Throws
/// InputError when the name is empty or already registered.
void register_generator(const std::string& name, GeneratorFactory factory);
/// Names of the registered generators: the built-in ones in a fixed order, then those added.
std::vector<std::string> generator_names();
/// A generator by name with default settings; InputError naming the known ones (and the
/// nearest) otherwise.
std::unique_ptr<CandidateGenerator> make_generator(const std::string& name);
/// A generator by name with `settings` (the struct its factory takes, see GeneratorFactory).
std::unique_ptr<CandidateGenerator> make_generator(const std::string& name,
                                                   const std::any& settings);

struct PlanSettings {
  int n = 100;                    ///< stop after this many distinct force-closure grasps (> 0)
  double budget_s = 10;           ///< wall-clock budget in seconds (> 0; preparation included)
  std::uint64_t seed = 0;         ///< generator seed
  long max_candidates = 1000000;  ///< hard bound on evaluated candidates (> 0)
  /// The opened hand is slid back along -approach in these steps until collision-free, at
  /// most max_retreat in total; a candidate still colliding then is dropped (counted in
  /// collision_rejected and in candidates, never closed).
  double retreat_step = 0.005;
  double max_retreat = 0.06;
  /// How a candidate is turned into a closed hand. kPlace: at the candidate pose, slid back
  /// until collision-free, then close_hand (parallel jaws). kApproach: start approach_standoff
  /// behind the candidate pose (twice that if the hand collides there) and run
  /// hand::approach_and_close along the approach (power: to contact; precision: short of it).
  /// kAuto: kApproach for hands with a revolute closing joint, else kPlace
  /// (places_by_approach).
  enum class Placement { kAuto, kPlace, kApproach } placement = Placement::kAuto;
  double approach_standoff = 0.15;
  /// Non-empty: every candidate opens to this preshape instead of the generator's (e.g.
  /// "power_cylindrical" for the Barrett-like hand). Empty: the generator's, and where the
  /// generator has no preference the hand's default preshape (HandModel::default_preshape).
  std::string preshape;
  /// Scoring: the default scoring (GraspEvalSettings, scoring_closing_settings()) without the
  /// wrench volume (slow). The closing's preshape is each candidate's.
  GraspEvalSettings eval = [] {
    GraspEvalSettings e;
    e.compute_volume = false;
    return e;
  }();
  DistinctSettings distinct;
  /// The scene beyond the object (optional): true when the opened hand with its TCP at `tcp`
  /// (object frame) and joints `q` would hit it, e.g. reach under the table the object rests
  /// on. Such poses are passed over like poses that intersect the object: kPlace slides the
  /// hand further back, kApproach starts further out. Empty: only the object counts.
  std::function<bool(const Pose& tcp, std::span<const double> q)> hand_blocked;
  /// Optional: a distinct force-closure grasp is kept only when this returns true (e.g. the
  /// arm reaches it). A refused grasp counts in PlanResult::not_accepted, not toward `n`; its
  /// pose stays in the distinct index, so grasps within 1 cm / 15° of it are not tried again.
  std::function<bool(const Grasp&)> accept;
  /// With accept: stop (status no_result) once this many grasps were refused; < 0: no bound.
  long max_not_accepted = -1;
  bool record_candidates = false;  ///< fill PlanResult::records (tests, debugging)
  RankSettings rank;               ///< how PlanResult::grasps is ranked (grasp.hpp)
  /// Called about every progress_interval_s with (candidates, distinct_fc, elapsed s): the
  /// CLI's progress line. Empty: not called.
  std::function<void(long, long, double)> progress;
  /// Called with every distinct force-closure grasp as soon as it is kept (e.g. to commit it
  /// to the grasp database, so an interrupted run keeps what it found). Empty: not called.
  std::function<void(const Grasp&)> on_grasp;
  double progress_interval_s = 0.2;
};

/// True for hands that PlanSettings::Placement::kAuto places by approach: those with a
/// closing joint that is not prismatic (articulated fingers).
bool places_by_approach(const hand::HandModel& hand);

/// One evaluated candidate (PlanSettings::record_candidates).
struct CandidateRecord {
  GraspCandidate candidate;
  Pose pose = Pose::Identity();  ///< TCP pose closed at (after retreat)
  bool collision_rejected = false;
  bool force_closure = false;
  bool distinct = false;
};

struct PlanResult {
  Status status = Status::kOk;  ///< kOk: n reached; kTimeout: budget; kNoResult: generator dry
  std::string planner, hand;
  std::uint64_t seed = 0;
  long candidates = 0;          ///< candidates evaluated (collision-rejected ones included)
  long collision_rejected = 0;  ///< still colliding after the full retreat
  long missed = 0;              ///< placed, but fewer than two fingers touched the object
  long force_closure = 0;       ///< candidates that gave a valid force-closure grasp
  double fc_ratio = 0;          ///< force_closure / candidates
  long distinct_fc = 0;         ///< = grasps.size()
  long not_accepted = 0;        ///< distinct force-closure grasps PlanSettings::accept refused
  double time_s = 0;            ///< wall time of the whole run (preparation included)
  double prepare_s = 0;         ///< of which the generator's preparation
  std::string settings_json, stats_json;
  /// Distinct force-closure grasps ranked by physics_score, best first (Grasp::rank; the
  /// order they were found: candidate_index, and the order PlanSettings::on_grasp saw them).
  std::vector<Grasp> grasps;
  std::vector<CandidateRecord> records;
};

/// The one place that turns a candidate into a grasp: the hand placed (kPlace: slid back
/// until free; kApproach: moved along the approach to contact), closed, scored (force closure,
/// then ε for a kept one), kept when it is distinct from those kept before. plan_grasps runs
/// every candidate of a generator through it; planners that make their own candidates (the
/// motion module's Grasp-RRT) use it directly. The object, hand and settings must outlive it.
class CandidateEvaluator {
 public:
  enum class Outcome { kCollision, kMissed, kNotForceClosure, kDuplicate, kKept };
  /// Throws InputError for an unknown preshape in `settings`.
  CandidateEvaluator(const ObjectContext& object, const hand::HandModel& hand,
                     const PlanSettings& settings);
  ~CandidateEvaluator();
  CandidateEvaluator(CandidateEvaluator&&) noexcept;
  /// Evaluates `c` (its preshape replaced by settings.preshape when that is set). On kKept,
  /// `out` holds the grasp (hand, type, candidate, preshape, final joints, pose, contacts,
  /// force closure, ε, norm; the caller adds planner, settings, seed and index). `pose` gets
  /// the TCP pose the hand was closed at (or last tried).
  Outcome evaluate(GraspCandidate c, const Deadline& deadline, Grasp& out, Pose& pose);

 private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Runs `generator` on the object with `hand`. Throws InputError for n ≤ 0, a non-positive or
/// NaN budget, max_candidates ≤ 0, or what the generator's prepare throws.
PlanResult plan_grasps(CandidateGenerator& generator, const ObjectContext& object,
                       const hand::HandModel& hand, const PlanSettings& settings);
/// The same with a generator made by name.
PlanResult plan_grasps(const std::string& planner, const ObjectContext& object,
                       const hand::HandModel& hand, const PlanSettings& settings);

}  // namespace pickplan::grasp
