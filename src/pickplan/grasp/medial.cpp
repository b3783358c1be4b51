// Medial balls (shrinking ball) and the two medial planners: `medial` (slices of the medial
// axis along the object's principal axes, clustered; symmetry axes and planes per slice) and
// `medial-grid` (grid index over ball centres, PCA of neighbouring centres per ball).
#include "pickplan/grasp/medial.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <unordered_map>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/sampling.hpp"
#include "pickplan/grasp/closing_prediction.hpp"
#include "pickplan/grasp/detail/distinct_index.hpp"
#include "pickplan/grasp/detail/generators.hpp"
#include "pickplan/grasp/detail/medial_jaw.hpp"
#include "pickplan/grasp/detail/medial_prediction.hpp"
#include "pickplan/grasp/detail/medial_sites.hpp"
#include "pickplan/grasp/generator_settings.hpp"
#include "pickplan/quality/epsilon.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::grasp {

const char* to_string(MedialClass c) {
  switch (c) {
    case MedialClass::kPoint:
      return "point";
    case MedialClass::kAxis:
      return "axis";
    case MedialClass::kPlaneRim:
      return "plane_rim";
    case MedialClass::kPlaneInside:
      return "plane_inside";
  }
  return "?";
}

namespace {

using detail::ClosingModel;
using detail::Pca;
using detail::PointGrid;
using detail::Site;
using detail::pca;
using detail::perpendicular_part;
using detail::revolution_sites;
using detail::rotate_about;
using detail::spoke_axis;
using detail::spoke_normal;
using detail::tree_sites;
using detail::ClosingPrediction;
using detail::HandShape;
using detail::JawCheck;
using detail::PredictFail;
using detail::approach_check;
using detail::closing_model;
using detail::hand_shape;
using detail::jaw_check;
using detail::predict_closing;
using hand::HandModel;

using detail::random_perpendicular;


// Shared by both medial planners: settings, ball computation, and the candidate stream over
// sites (first round exact directions, later rounds jittered).

void check_common(const char* planner, const MedialCommonSettings& s) {
  detail::check_finite(planner, "min_object_angle", s.min_object_angle);
  detail::check_positive(planner, "aperture_fraction", s.aperture_fraction);
  detail::check_finite(planner, "min_diameter", s.min_diameter);
  detail::check_positive(planner, "rounds", s.rounds);
  detail::check_finite(planner, "jitter", s.jitter);
  detail::check_positive(planner, "cone_fraction", s.cone_fraction);
  detail::check_finite(planner, "max_retreat", s.max_retreat);
  detail::check_finite(planner, "patch_tolerance", s.patch_tolerance);
  detail::check_positive(planner, "width_factor", s.width_factor);
  detail::check_positive(planner, "fc_friction_fraction", s.fc_friction_fraction);
  detail::check_positive(planner, "balls.samples", s.balls.samples);
}

class MedialBase : public CandidateGenerator {
 protected:
  MedialBase(std::string name, const MedialCommonSettings& settings)
      : CandidateGenerator(std::move(name)), c_(settings) {
    check_common(this->name().c_str(), settings);
  }

  MedialCommonSettings c_;


  MedialBalls balls_;
  std::vector<std::size_t> kept_;  // indices into balls_.balls after the angle and size filters
  std::vector<Site> sites_;
  Rng rng_;
  std::size_t cursor_ = 0;
  int round_ = 0;
  const ObjectContext* object_ = nullptr;
  double half_aperture_ = 0, clearance_ = 0;
  static constexpr int kApproachTries = 8;
  static constexpr int kDeadVisits = 2;
  static constexpr int kBallTries = 2048;
  int ball_fails_ = 0;
  double cone_cos_ = 1;
  double centre_cone_cos_ = 1;  // the full friction cone, for the rays from the site
  long stats_revolution_ = 0;
  long stats_spikes_ = 0, stats_branches_ = 0;  // medial: tree_sites
  // TCP poses already emitted (the driver's distinctness, 1 cm / 15°: a proposal near one of
  // them would only repeat a grasp), and for articulated hands the proposals (before the
  // prediction) that passed it.
  detail::DistinctIndex emitted_;
  detail::DistinctIndex proposed_;
  HandShape shape_;
  ClosingModel closing_;
  std::unique_ptr<ClosingPrediction> prediction_;
  const HandModel* hand_ = nullptr;
  Deadline deadline_;
  struct {
    long checked = 0, emitted = 0, realigned = 0, from_balls = 0, repeats = 0;
    long fail[5] = {0, 0, 0, 0, 0};  // approach (articulated) / retreat, miss, width, cone
    long predicted = 0, flipped = 0, predict_passed = 0;
    double predict_s = 0;
    long predict_fail[4] = {0, 0, 0, 0};  // -, approach, fingers, not FC
  } stats_;

  nlohmann::json base_settings() const {
    return {{"samples", c_.balls.samples},
            {"min_object_angle_deg", c_.min_object_angle * 180.0 / M_PI},
            {"aperture_fraction", c_.aperture_fraction},
            {"min_diameter_m", c_.min_diameter},
            {"rounds", c_.rounds},
            {"prechecks", c_.prechecks},
            {"cone_fraction", c_.cone_fraction},
            {"width_factor", c_.width_factor},
            {"skip_repeats", c_.skip_repeats},
            {"revolution_slices", c_.revolution_slices},
            {"predict_closing", c_.predict_closing && closing_.ok},
            {"fc_friction_fraction", c_.fc_friction_fraction}};
  }

  void compute_balls(const ObjectContext& object, const HandModel& hand, std::uint64_t seed,
                     const Deadline& deadline) {
    if (!object.solid && !object.open_oriented) {
      throw InputError("planner '" + name() +
                       "' needs a closed or at least consistently outward-oriented mesh (it "
                       "computes the medial axis of the solid); run `pickplan mesh repair` or "
                       "use the surface-normal or antipodal planner");
    }
    auto settings = c_.balls;
    settings.open_surface = !object.solid;
    balls_ = compute_medial_balls(object.mesh, object.bvh, object.rays, settings, seed, deadline);
    kept_.clear();
    const double max_d = c_.aperture_fraction * hand.max_aperture;
    for (std::size_t i = 0; i < balls_.balls.size(); ++i) {
      const auto& b = balls_.balls[i];
      if (b.object_angle < c_.min_object_angle) continue;
      if (2 * b.radius > max_d || 2 * b.radius < c_.min_diameter) continue;
      kept_.push_back(i);
    }
    sites_.clear();
    object_ = &object;
    half_aperture_ = 0.5 * hand.max_aperture;
    clearance_ = hand.max_aperture;
    rng_.reseed(seed ^ 0x5bd1e995ULL);
    cursor_ = 0;
    round_ = 0;
    shape_ = hand_shape(hand);
    hand_ = &hand;
    closing_ = {};
    prediction_.reset();
    if (c_.predict_closing && !shape_.parallel) {
      closing_ = closing_model(hand, closing_preshape().empty() ? hand.default_preshape : closing_preshape());
      if (closing_.ok) prediction_ = std::make_unique<ClosingPrediction>();
    }
    cone_cos_ = std::cos(c_.cone_fraction * std::atan(hand.friction));
    centre_cone_cos_ = std::cos(std::atan(hand.friction));
    deadline_ = deadline;
    emitted_.clear();
    proposed_.clear();
    stats_ = {};
    stats_revolution_ = 0;
    stats_spikes_ = stats_branches_ = 0;
    ball_fails_ = 0;
  }

  // Adds revolution_sites (below) to the sites, then shuffles them.
  void finish_sites(const Deadline& deadline);

  void shuffle_sites() {
    for (std::size_t i = sites_.size(); i > 1; --i) {
      std::swap(sites_[i - 1], sites_[rng_.uniform_int(i)]);
    }
  }

  // Approach and closing directions for a site; `exact` = the site's own directions,
  // otherwise jittered about the site's axis.
  // `wide`: re-aiming after the site's own directions failed the pre-checks: axes turn the
  // closing by up to ±90° about the axis, rims take any approach within the sheet.
  void propose(const Site& s, bool exact, bool wide, Vec3& approach, Vec3& closing) {
    const double turn = exact ? 0.0 : rng_.uniform(-c_.jitter, c_.jitter);
    switch (s.kind) {
      case MedialClass::kPoint:
        if (s.branch) {
          // A junction: approach along the normal of its branches' plane, closing across the
          // vertex ball (turned about the approach on later proposals).
          approach = rng_.uniform() < 0.5 ? s.axis : Vec3(-s.axis);
          closing = exact ? s.closing : rotate_about(s.closing, s.axis, rng_.uniform(-M_PI, M_PI));
          break;
        }
        // Close along the spokes (tilted by up to the jitter angle), approach around them.
        closing = exact ? s.closing
                        : rotate_about(s.closing, random_perpendicular(s.closing, rng_), turn);
        approach = random_perpendicular(closing, rng_);
        break;
      case MedialClass::kAxis: {
        if (s.tip) {
          // A spike's tip: the hand comes from beyond the tip along the spike (axis points
          // outward), closing across it, turned about the spike on later proposals.
          closing = exact ? s.closing : rotate_about(s.closing, s.axis, rng_.uniform(-M_PI, M_PI));
          approach = -s.axis;
          break;
        }
        // Close across the axis (along the ball's spokes first; later rounds turn the hand
        // about the axis by up to ±90°: round bars and handles hold from every side, and a
        // turned hand clears what lies beside them), approach perpendicular to both.
        if (exact) {
          closing = s.closing;
        } else if (wide) {
          closing = rotate_about(s.closing, s.axis, rng_.uniform(-M_PI / 2, M_PI / 2));
        } else {
          // A spoke, or the bend's normal or binormal (a curved handle holds best when closed
          // along the normal of the plane it bends in), turned by up to ±jitter/3.
          const double pick = rng_.uniform();
          const Vec3 base = pick < 1.0 / 3   ? s.closing
                            : pick < 2.0 / 3 ? s.bend
                                             : s.axis.cross(s.bend);
          closing = rotate_about(base, s.axis, turn / 3);
        }
        if (s.revolution && !exact) {
          // A circle about the axis: every turn about it is the same grasp of the part (new
          // poses), and the hand may also come along the axis itself (a cap from above).
          closing = rotate_about(s.closing, s.axis, rng_.uniform(-M_PI, M_PI));
          if (rng_.uniform() < 1.0 / 3) {
            approach = rng_.uniform() < 0.5 ? s.axis : Vec3(-s.axis);
            break;
          }
        }
        approach = s.axis.cross(closing).normalized();
        if (rng_.uniform() < 0.5) approach = -approach;
        break;
      }
      case MedialClass::kPlaneRim:
        // Articulated hands (their closing predicted): half the re-aimed proposals come across
        // the sheet (the palm on its face, the fingers closing over the rim), since along it
        // the palm stops on the rim's edge (a thin sheet's edge, whose contacts the driver
        // picks arbitrarily among its touching points) and the fingers meet the edge.
        if (wide && prediction_ && rng_.uniform() < 0.5) {
          approach = rng_.uniform() < 0.5 ? s.axis : Vec3(-s.axis);
          closing = rotate_about(s.inward, s.axis, turn);
          break;
        }
        closing = s.axis;
        approach = rotate_about(s.inward, s.axis, wide ? rng_.uniform(-M_PI, M_PI) : turn);
        break;
      case MedialClass::kPlaneInside:
        approach = rng_.uniform() < 0.5 ? s.axis : Vec3(-s.axis);
        closing = random_perpendicular(s.axis, rng_);
        break;
    }
  }

  // One proposal for site s into c (start point, depth, type, approach, roll); `exact` = the
  // site's own directions.
  void fill(const Site& s, bool exact, bool wide, GraspCandidate& c, Vec3& closing) {
    c.start_point = s.center;
    c.preshape.clear();  // the hand's default
    // Rims: put the TCP a ball radius past the rim ball so the fingers overlap the part.
    c.depth = s.kind == MedialClass::kPlaneRim ? s.radius : 0.0;
    if (!exact) {
      // Later proposals also move along the feature: along the axis or the rim (up to one
      // sample spacing) and deeper from the rim (up to one ball radius), so revisits are new
      // grasps.
      // Re-aimed (wide) proposals slide three times as far: the pre-checks decide where the
      // pads still hold.
      const double h = (wide ? 3 : 1) * balls_.sample_spacing;
      if (s.kind == MedialClass::kAxis && !s.revolution && !s.tip)
        c.start_point += rng_.uniform(-h, h) * s.axis;
      if (s.kind == MedialClass::kPlaneRim) {
        c.depth += rng_.uniform(0, 1) * s.radius;
        const Vec3 along_rim = s.axis.cross(s.inward);
        if (along_rim.norm() > 1e-9) c.start_point += rng_.uniform(-h, h) * along_rim.normalized();
      }
      // A slide past the end of the feature leaves the object: stay at the site. (Jaw
      // pre-checks find that themselves: from outside, the rays along the closing axis enter
      // the part instead of leaving it, and fail the cone test.)
      if (c_.prechecks &&
          !(shape_.parallel || (shape_.virtual_jaw && c_.virtual_jaw && !prediction_)) &&
          !object_->bvh.inside(c.start_point))
        c.start_point = s.center;
    }
    static constexpr const char* kTypes[] = {"precision_sphere", "power_cylindrical",
                                             "power_parallel", "precision_pinch"};
    c.grasp_type = kTypes[static_cast<int>(s.kind)];
    Vec3 approach = Vec3::UnitZ();
    propose(s, exact, wide, approach, closing);
    // A circle approached from its side also holds along chords off its centre (the rim's
    // normals tilt by asin(offset / r) from the closing axis; the pad pre-check keeps those
    // within the cone): the TCP moves up to 0.6 r along the approach (from the side) or across
    // the closing (along the axis).
    if (s.revolution && !exact) {
      const double off = rng_.uniform(-0.6, 0.6) * s.radius;
      if (std::abs(approach.dot(s.axis)) < 0.5)
        c.depth += off;
      else  // along the axis: the chord moves sideways, across the closing
        c.start_point += off * s.axis.cross(closing).normalized();
    }
    c.approach = approach;
    c.roll = roll_for_closing(approach, closing);
  }

  // The longest chord through site s along the closing axis a grasp there may close across:
  // its ball's diameter with slack (faceting, a tilted closing axis).
  double width_limit(const Site& s) const { return c_.width_factor * 2 * s.radius + 0.002; }

  // The pre-checks for one proposal; may move its depth (parallel jaws: to where the opened
  // hand is free, so the driver does not slide it off the site).
  bool check(const Site& s, GraspCandidate& c, const Vec3& closing) {
    // Parallel jaws: a proposal that already lies within 1 cm / 15° of an emitted grasp is
    // taken as a repeat before its pre-checks (they only move the hand back along the approach
    // or re-aim the closing) and skipped without sweeping the pads: on a dense sheet part (the
    // blade) three in four proposals, from neighbouring rim sites.
    if (c_.skip_repeats && shape_.parallel && !emitted_.is_new(candidate_tcp_pose(c, c.depth))) {
      ++stats_.repeats;
      return false;
    }
    if (!check_geometry(s, c, closing)) return false;
    if (!c_.skip_repeats) return true;
    const Pose p = candidate_tcp_pose(c, c.depth);
    if (!emitted_.is_new(p)) {
      ++stats_.repeats;
      return false;
    }
    emitted_.insert(p);
    return true;
  }

  bool check_geometry(const Site& s, GraspCandidate& c, const Vec3& closing) {
    ++stats_.checked;
    const Vec3 centre = c.start_point + c.depth * c.approach;
    if (!c_.prechecks) {
      return detail::approach_clear(*object_, centre, c.approach, closing, half_aperture_,
                                    clearance_);
    }
    if (shape_.parallel || (shape_.virtual_jaw && c_.virtual_jaw && !prediction_)) {
      const double max_retreat = shape_.parallel ? c_.max_retreat : 1.0;  // approach: any depth
      auto j = jaw_check(*object_, shape_, c.start_point, c.approach, closing, c.depth, max_retreat,
                         cone_cos_, centre_cone_cos_, c_.patch_tolerance, width_limit(s));
      if (j.fail == JawCheck::Fail::kCone) {
        // Re-aim once: turn the closing axis (about the approach) toward the direction the two
        // touched surfaces face each other along, then check again.
        Vec3 y = j.normal_pos - j.normal_neg;
        y -= y.dot(c.approach) * c.approach;
        if (y.norm() > 1e-9) {
          const double depth0 = c.depth;
          const Vec3 y_new = y.normalized();
          j = jaw_check(*object_, shape_, c.start_point, c.approach, y_new, depth0, max_retreat,
                        cone_cos_, centre_cone_cos_, c_.patch_tolerance, width_limit(s));
          if (j.ok) {
            c.roll = roll_for_closing(c.approach, y_new);
            ++stats_.realigned;
          }
        }
      }
      if (!j.ok) {
        ++stats_.fail[static_cast<int>(j.fail)];
        return false;
      }
      c.depth = j.depth;
      return shape_.parallel || check_prediction(c);
    }
    if (!approach_check(*object_, centre, c.approach, closing, half_aperture_, s.radius,
                        clearance_)) {
      ++stats_.fail[0];
      return false;
    }
    return check_prediction(c);
  }

  // Articulated hands: the predicted approach and closing must give force closure, with the
  // candidate's roll or (finger 3 on the other side) turned by 180°. Sets the depth to where
  // the approach is predicted to stop (the driver starts its standoff behind it).
  bool check_prediction(GraspCandidate& c) {
    if (!prediction_) return true;
    // A proposal within 1 cm / 15° of one whose prediction passed runs down (nearly) the same
    // approach line with the same roll: its prediction would stop at the same depth and give
    // a repeat, so it is skipped before predicting.
    const Pose proposal = candidate_tcp_pose(c, c.depth);
    if (c_.skip_repeats && !proposed_.is_new(proposal)) {
      ++stats_.repeats;
      return false;
    }
    PredictFail fail = PredictFail::kNone;
    const Stopwatch clock;
    struct Add {
      const Stopwatch& c;
      double& total;
      ~Add() { total += c.seconds(); }
    } add_time{clock, stats_.predict_s};
    for (int flip = 0; flip < 2; ++flip) {
      const double roll = c.roll + flip * M_PI;
      GraspCandidate t = c;
      t.roll = roll;
      const Pose P = candidate_tcp_pose(t, 0);
      double depth = 0;
      ++stats_.predicted;
      fail = predict_closing(*object_, *hand_, closing_, *prediction_, c.start_point,
                             P.linear().col(0), P.linear().col(1), P.linear().col(2),
                             c_.fc_friction_fraction * hand_->friction, depth);
      if (fail == PredictFail::kNone) {
        ++stats_.predict_passed;
        proposed_.insert(proposal);
        c.roll = std::remainder(roll, 2 * M_PI);
        c.depth = depth;
        stats_.flipped += flip;
        return true;
      }
    }
    ++stats_.predict_fail[static_cast<int>(fail)];
    return false;
  }

  bool do_next(GraspCandidate& c) override {
    // Visit sites in turn; each visit tries up to kApproachTries proposals (the site's exact
    // directions first, on its first visit) and emits the first that passes the pre-checks.
    // A site none of whose proposals passed on its last kDeadVisits visits (and never once)
    // is dropped. At the deadline the last proposal is emitted unchecked (the driver stops).
    // When the sites are spent, the kept balls themselves are proposed (from_balls).
    std::size_t dry_visits = 0;
    while (!sites_.empty() && round_ < c_.rounds) {
      Site& s = sites_[cursor_];
      const bool first_visit = round_ == 0;
      if (++cursor_ >= sites_.size()) {
        cursor_ = 0;
        ++round_;
      }
      if (s.dead) {
        if (++dry_visits > sites_.size()) break;  // every site dropped
        continue;
      }
      Vec3 closing = Vec3::UnitY();
      for (int k = 0; k < kApproachTries; ++k) {
        // Re-aim after half the tries failed; on revisits also half the time at random (the
        // pre-checks keep what holds, and the sites' wider neighbourhoods give new grasps).
        const bool wide =
            c_.prechecks && (k >= kApproachTries / 2 || (!first_visit && rng_.uniform() < 0.75));
        fill(s, first_visit && k == 0, wide, c, closing);
        if (deadline_.expired()) return true;
        if (check(s, c, closing)) {
          ++s.passed;
          s.failed = 0;
          ++stats_.emitted;
          return true;
        }
      }
      if (s.passed == 0 && ++s.failed >= kDeadVisits) s.dead = true;
      if (++dry_visits > 4 * sites_.size() + 64) break;  // nothing passes any more
    }
    return c_.prechecks && from_balls(c);
  }

  // Fallback stream once the sites are spent: a random kept ball as a point site (closing
  // along its spokes, approach any direction perpendicular to them), through the same
  // pre-checks; ends after kBallTries proposals in a row fail.
  bool from_balls(GraspCandidate& c) {
    if (kept_.empty()) return false;
    Vec3 closing = Vec3::UnitY();
    while (ball_fails_ < kBallTries) {
      const MedialBall& b = balls_.balls[kept_[rng_.uniform_int(kept_.size())]];
      Site s;
      s.kind = MedialClass::kPoint;
      s.center = b.center;
      s.radius = b.radius;
      s.closing = spoke_axis(b);
      fill(s, false, false, c, closing);
      if (deadline_.expired()) return true;
      if (check(s, c, closing)) {
        ball_fails_ = 0;
        ++stats_.emitted;
        ++stats_.from_balls;
        return true;
      }
      ++ball_fails_;
    }
    return false;
  }

  std::string stats_json() const override {
    int counts[4] = {0, 0, 0, 0};
    for (const auto& s : sites_) ++counts[static_cast<int>(s.kind)];
    return nlohmann::json{{"balls", balls_.balls.size()},
                          {"balls_kept", kept_.size()},
                          {"balls_rejected", balls_.rejected},
                          {"balls_complete", balls_.complete},
                          {"sample_spacing_m", balls_.sample_spacing},
                          {"sites", sites_.size()},
                          {"sites_point", counts[0]},
                          {"sites_axis", counts[1]},
                          {"sites_plane_rim", counts[2]},
                          {"sites_plane_inside", counts[3]},
                          {"proposals_checked", stats_.checked},
                          {"proposals_emitted", stats_.emitted},
                          {"proposals_realigned", stats_.realigned},
                          {"proposals_from_balls", stats_.from_balls},
                          {"proposals_repeated", stats_.repeats},
                          {"fail_approach", stats_.fail[0]},
                          {"fail_retreat", stats_.fail[1]},
                          {"fail_miss", stats_.fail[2]},
                          {"fail_width", stats_.fail[3]},
                          {"fail_cone", stats_.fail[4]},
                          {"sites_revolution", stats_revolution_},
                          {"sites_spike_tips", stats_spikes_},
                          {"sites_branches", stats_branches_},
                          {"predictions", stats_.predicted},
                          {"predicted_flipped", stats_.flipped},
                          {"predictions_passed", stats_.predict_passed},
                          {"predictions_s", stats_.predict_s},
                          {"predict_fail_approach", stats_.predict_fail[1]},
                          {"predict_fail_fingers", stats_.predict_fail[2]},
                          {"predict_fail_not_fc", stats_.predict_fail[3]}}
        .dump();
  }
};

void MedialBase::finish_sites(const Deadline& deadline) {
  if (c_.revolution_slices && object_ != nullptr) {
    auto extra =
        revolution_sites(*object_, sites_, balls_.sample_spacing,
                         c_.aperture_fraction * 2 * half_aperture_, centre_cone_cos_, 256, deadline);
    stats_revolution_ = static_cast<long>(extra.size());
    sites_.insert(sites_.end(), extra.begin(), extra.end());
  }
  shuffle_sites();
}

/// medial-grid: a grid index over the kept ball centres; per ball the PCA of the centres within
/// max(3 · sample spacing, its radius): spread below point_spread · r → point; λ2/λ1 below
/// axis_ratio → symmetry axis (approach perpendicular to it, closing across it); else a sheet
/// with normal = the ball's spoke, rim when the neighbours' centroid is offset in the sheet by
/// more than rim_offset · the neighbourhood radius (approach from the rim inward, closing along
/// the sheet normal), else inside (approach along the normal; only when plane_inside is on).
class MedialGrid final : public MedialBase {
 public:
  using Settings = MedialGridSettings;
  explicit MedialGrid(const Settings& s) : MedialBase("medial-grid", s.common), s_(s) {
    detail::check_positive("medial-grid", "neighbour_spacings", s.neighbour_spacings);
    detail::check_finite("medial-grid", "axis_ratio", s.axis_ratio);
    detail::check_finite("medial-grid", "point_spread", s.point_spread);
    detail::check_finite("medial-grid", "rim_offset", s.rim_offset);
  }
  std::string settings_json() const override {
    auto j = base_settings();
    j["neighbour_spacings"] = s_.neighbour_spacings;
    j["axis_ratio"] = s_.axis_ratio;
    j["point_spread"] = s_.point_spread;
    j["rim_offset"] = s_.rim_offset;
    j["plane_inside"] = s_.plane_inside;
    return j.dump();
  }

 protected:
  void do_prepare(const ObjectContext& object, const HandModel& hand, std::uint64_t seed,
                  const Deadline& deadline) override {
    compute_balls(object, hand, seed, deadline);
    const auto& balls = balls_.balls;
    std::vector<Vec3> centres;
    centres.reserve(kept_.size());
    for (std::size_t i : kept_) centres.push_back(balls[i].center);
    const double base_radius = s_.neighbour_spacings * balls_.sample_spacing;
    const PointGrid grid(centres, std::max(base_radius, 1e-6));
    std::vector<std::size_t> nb, nb_balls;
    for (std::size_t k = 0; k < kept_.size(); ++k) {
      if ((k & 63) == 63 && deadline.expired()) break;
      const MedialBall& b = balls[kept_[k]];
      const double rad = std::max(base_radius, b.radius);
      grid.within(b.center, rad, nb);
      const Pca p = pca(nb.size(), [&](std::size_t i) { return centres[nb[i]]; });
      Site s;
      s.center = b.center;
      s.radius = b.radius;
      s.closing = spoke_axis(b);
      if (nb.size() < 3 || std::sqrt(p.values[0]) < s_.point_spread * b.radius) {
        s.kind = MedialClass::kPoint;
      } else if (p.values[1] < s_.axis_ratio * p.values[0]) {
        s.kind = MedialClass::kAxis;
        s.axis = p.vectors.col(0);
        s.closing = perpendicular_part(s.closing, s.axis);
        s.bend = perpendicular_part(p.vectors.col(1), s.axis);
      } else {
        // Sheet normal: the neighbours' mean spoke direction (one ball's spokes are noisy).
        nb_balls.clear();
        for (std::size_t i : nb) nb_balls.push_back(kept_[i]);
        Vec3 nrm = spoke_normal(balls, nb_balls, p.vectors.col(2));
        if (nrm.dot(s.closing) < 0) nrm = -nrm;
        s.axis = nrm;
        Vec3 off = p.mean - b.center;
        off -= off.dot(nrm) * nrm;
        if (off.norm() > s_.rim_offset * rad) {
          s.kind = MedialClass::kPlaneRim;
          s.inward = off.normalized();
        } else {
          s.kind = MedialClass::kPlaneInside;
          if (!s_.plane_inside) continue;
        }
      }
      sites_.push_back(s);
    }
    finish_sites(deadline);
  }

 private:
  Settings s_;
};

/// medial: the kept balls sliced along the object's three principal axes (slab thickness
/// 2 × sample spacing), each slice's centres clustered (single linkage at 2.5 × spacing);
/// a compact cluster is where a symmetry axis crosses the slice (approach within the slice,
/// closing across the axis), an elongated one is the trace of a symmetry plane: its two ends are
/// rims (approach from the end inward along the trace), its middle is approached along the
/// slicing axis; the closing direction (hand roll) is the sheet normal from the balls' spokes.
class Medial final : public MedialBase {
 public:
  using Settings = MedialSettings;
  explicit Medial(const Settings& s) : MedialBase("medial", s.common), s_(s) {
    detail::check_positive("medial", "slice_spacings", s.slice_spacings);
    detail::check_positive("medial", "link_spacings", s.link_spacings);
    detail::check_finite("medial", "compact_spread", s.compact_spread);
  }
  std::string settings_json() const override {
    auto j = base_settings();
    j["slice_spacings"] = s_.slice_spacings;
    j["link_spacings"] = s_.link_spacings;
    j["compact_spread"] = s_.compact_spread;
    j["tree_sites"] = s_.tree_sites;
    j["tree_min_chain"] = s_.tree_min_chain;
    j["tree_branches"] = s_.tree_branches;
    return j.dump();
  }

 protected:
  void do_prepare(const ObjectContext& object, const HandModel& hand, std::uint64_t seed,
                  const Deadline& deadline) override {
    compute_balls(object, hand, seed, deadline);
    const auto& balls = balls_.balls;
    // Principal axes of the kept centres: the directions to slice along.
    const Pca axes = pca(kept_.size(), [&](std::size_t i) { return Vec3(balls[kept_[i]].center); });
    const double h = s_.slice_spacings * balls_.sample_spacing;
    const double link = s_.link_spacings * balls_.sample_spacing;
    std::vector<std::size_t> members, cluster, stack, nb;
    std::vector<Vec3> pts;
    for (int k = 0; k < 3 && !deadline.expired(); ++k) {
      const Vec3 ax = axes.vectors.col(k).normalized();
      std::map<long, std::vector<std::size_t>> slices;  // slice number → kept-ball indices
      for (std::size_t i : kept_) {
        slices[static_cast<long>(std::floor(ax.dot(balls[i].center - axes.mean) / h))].push_back(i);
      }
      for (auto& [slice, idx] : slices) {
        if (deadline.expired()) break;
        pts.clear();
        for (std::size_t i : idx) pts.push_back(balls[i].center);
        const PointGrid grid(pts, std::max(link, 1e-6));
        std::vector<char> seen(pts.size(), 0);
        for (std::size_t s0 = 0; s0 < pts.size(); ++s0) {
          if (seen[s0]) continue;
          cluster.clear();
          stack.assign(1, s0);
          seen[s0] = 1;
          while (!stack.empty()) {
            if (deadline.expired()) {  // budget: keep the sites found so far
              shuffle_sites();
              return;
            }
            const std::size_t a = stack.back();
            stack.pop_back();
            cluster.push_back(a);
            grid.within(pts[a], link, nb);
            for (std::size_t b : nb)
              if (!seen[b]) seen[b] = 1, stack.push_back(b);
          }
          members.clear();
          for (std::size_t a : cluster) members.push_back(idx[a]);
          add_cluster_sites(balls, members, ax);
        }
      }
    }
    if (s_.tree_sites && !deadline.expired()) {
      auto extra = tree_sites(balls, kept_, link, s_.tree_min_chain, stats_spikes_, stats_branches_);
      for (const auto& e : extra)
        if (e.tip || s_.tree_branches) sites_.push_back(e);
    }
    finish_sites(deadline);
  }

 private:
  void add_cluster_sites(const std::vector<MedialBall>& balls,
                         const std::vector<std::size_t>& members, const Vec3& ax) {
    // Flatten to the slice plane.
    const Pca p = pca(members.size(), [&](std::size_t i) {
      const Vec3 c = balls[members[i]].center;
      return Vec3(c - c.dot(ax) * ax);
    });
    double r_mean = 0;
    for (std::size_t i : members) r_mean += balls[i].radius;
    r_mean /= static_cast<double>(members.size());
    const Vec3 mean3 = p.mean + [&] {
      double t = 0;
      for (std::size_t i : members) t += balls[i].center.dot(ax);
      return Vec3(t / static_cast<double>(members.size()) * ax);
    }();
    Site s;
    s.radius = r_mean;
    if (std::sqrt(p.values[0]) < s_.compact_spread * std::max(r_mean, balls_.sample_spacing)) {
      s.kind = MedialClass::kAxis;  // a symmetry axis crosses this slice
      s.center = mean3;
      s.axis = ax;
      std::size_t nearest = members.front();
      for (std::size_t i : members)
        if ((balls[i].center - mean3).squaredNorm() < (balls[nearest].center - mean3).squaredNorm())
          nearest = i;
      s.closing = perpendicular_part(spoke_axis(balls[nearest]), ax);
      s.bend = s.closing;
      sites_.push_back(s);
      return;
    }
    const Vec3 w = p.vectors.col(0).normalized();  // trace direction in the slice
    const Vec3 nrm = spoke_normal(balls, members, p.vectors.col(1));
    // Ends of the trace: rims; approach from each end inward.
    std::size_t lo = members.front(), hi = members.front();
    for (std::size_t i : members) {
      if (balls[i].center.dot(w) < balls[lo].center.dot(w)) lo = i;
      if (balls[i].center.dot(w) > balls[hi].center.dot(w)) hi = i;
    }
    auto in_sheet = [&](Vec3 v) {
      v -= v.dot(nrm) * nrm;
      return v.norm() > 1e-12 ? Vec3(v.normalized()) : w;
    };
    s.kind = MedialClass::kPlaneRim;
    s.axis = nrm;
    s.center = balls[lo].center;
    s.radius = balls[lo].radius;
    s.inward = in_sheet(w);
    sites_.push_back(s);
    s.center = balls[hi].center;
    s.radius = balls[hi].radius;
    s.inward = in_sheet(-w);
    sites_.push_back(s);
    // Middle of the trace, approached along the slicing axis (within the sheet).
    s.center = mean3;
    s.radius = r_mean;
    s.inward = in_sheet(ax);
    sites_.push_back(s);
    s.inward = -s.inward;
    sites_.push_back(s);
  }

  Settings s_;
};

}  // namespace

PredictedClosing predict_articulated_closing(const ObjectContext& object,
                                             const hand::HandModel& hand,
                                             const std::string& preshape,
                                             const GraspCandidate& candidate) {
  PredictedClosing r;
  const ClosingModel m = closing_model(hand, preshape);
  if (!m.ok) return r;
  r.modelled = true;
  ClosingPrediction w;
  const Pose P = candidate_tcp_pose(candidate, 0);
  r.fail = static_cast<PredictedClosing::Fail>(
      predict_closing(object, hand, m, w, candidate.start_point, P.linear().col(0),
                      P.linear().col(1), P.linear().col(2), hand.friction, r.depth));
  r.contacts = w.contacts;
  return r;
}

namespace detail {
GeneratorFactory medial_factory() { return generator_factory<Medial>(); }
GeneratorFactory medial_grid_factory() { return generator_factory<MedialGrid>(); }
}  // namespace detail

}  // namespace pickplan::grasp
