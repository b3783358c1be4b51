// `primitives`: the object decomposed into boxes, cylinders, spheres and cones
// (geometry::decompose_into_primitives) and Miller-style grasp rules per primitive (Miller,
// Knoop, Christensen & Allen, "Automatic grasp planning using shape primitives", ICRA 2003):
// start points, approach directions, rolls and a preshape per primitive kind.
//
//   box:      approach each face along its inward normal, at the face centre and at ±1/4 of the
//             face along the edge that is not the closing axis; closing parallel to each face
//             edge whose box width fits the hand (rolls 0° / 90° to the edges, then +180°);
//   cylinder: approach perpendicular to the axis, toward it, at 8 angles around it and at the
//             middle and ±0.3 of the height, closing across the diameter; onto the end caps along
//             the axis (closing across the cap, 4 rolls) when the diameter fits; from the side
//             closing along the axis when the height fits;
//   sphere:   approach toward the centre from 32 directions spread evenly (Fibonacci sphere),
//             rolls 0° and 90°;
//   cone:     like the cylinder side (closing perpendicular to the axis, where the local diameter
//             fits) and the caps that fit.
// Candidates come best-first: tier 0 (face centres, mid heights, main rolls), tier 1 (offsets,
// other rolls), tier 2 (the same turned by 180°); then the same tiers for the rules whose
// fingers would not meet the object inside the friction cone (two rays along the closing line:
// the object is wider than the primitive there, or its faces are slanted); last the rules whose
// approach line is blocked by the object (e.g. a face hidden behind another part). Within a
// tier the primitives take turns, largest area first. When the rules are exhausted the stream
// continues with seeded random jitter of the unblocked rules (positions along the face / axis,
// angles around the primitive, tilts and rolls), the first of up to 6 draws whose approach is
// free and whose contacts pass the friction-cone test, so the generator does not run dry.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/primitive_fit.hpp"
#include "pickplan/geometry/rotation.hpp"
#include "pickplan/grasp/detail/generators.hpp"
#include "pickplan/grasp/generator_settings.hpp"

namespace pickplan::grasp::detail {

namespace {

using geometry::FittedPrimitive;
using geometry::PrimitiveKind;

enum class Family : std::uint8_t { kBoxFace, kSide, kCap, kSphere, kAlongAxis };

// One grasp rule: a candidate plus what its jitter may vary.
struct Rule {
  int prim = 0;
  Family family = Family::kBoxFace;
  int tier = 0;
  Vec3 start = Vec3::Zero();
  Vec3 approach = Vec3::UnitZ();
  Vec3 closing = Vec3::UnitY();
  double depth = 0;
  // kBoxFace: face axis k, closing axis j, the other axis o, face side sign.
  int k = 0, j = 1, o = 2;
  double sign = 1;
  bool blocked = false;
};

// Would parallel fingers closing along `closing` through `centre` meet the object where its
// surface faces them? Rays from centre ± half_open · closing inward: each must enter the object
// (not start inside it) at a face whose outward normal is within the cone (cos_cone) around
// the side it faces. The cheap stand-in for "the contacts are antipodal".
bool antipodal_ok(const ObjectContext& object, const Vec3& centre, const Vec3& closing,
                  double half_open, double cos_cone) {
  for (const double side : {1.0, -1.0}) {
    geometry::Ray ray;
    ray.origin = centre + side * half_open * closing;
    ray.dir = -side * closing;
    ray.tmin = 0;
    ray.tmax = 2 * half_open;
    const auto hit = object.rays.intersect(ray);
    if (!hit.hit || hit.normal.dot(-ray.dir) < cos_cone) return false;
  }
  return true;
}

// A preshape of the hand whose taxonomy type is the first of `wanted` it has, else the hand's
// default preshape. `type` receives the preshape's type (or `fallback_type`).
std::string pick_preshape(const hand::HandModel& hand, std::initializer_list<const char*> wanted,
                          const char* fallback_type, std::string& type) {
  for (const char* w : wanted) {
    for (const auto& [name, sem] : hand.preshape_semantics) {
      if (sem.grasp_type == w) {
        type = sem.grasp_type;
        return name;
      }
    }
  }
  type = fallback_type;
  return hand.default_preshape;
}

class Primitives final : public CandidateGenerator {
 public:
  using Settings = PrimitivesSettings;
  explicit Primitives(const Settings& s) : CandidateGenerator("primitives"), s_(s) {
    check_positive("primitives", "aperture_fraction", s.aperture_fraction);
    check_positive("primitives", "cone_fraction", s.cone_fraction);
    check_finite("primitives", "min_part_aperture_fraction", s.min_part_aperture_fraction);
    check_finite("primitives", "depth_aperture_fraction", s.depth_aperture_fraction);
    check_positive("primitives", "side_angles", s.side_angles);
    check_positive("primitives", "sphere_directions", s.sphere_directions);
    check_finite("primitives", "tilt", s.tilt);
    check_finite("primitives", "roll_jitter", s.roll_jitter);
  }

  std::string settings_json() const override {
    return nlohmann::json{{"samples", s_.fit.samples},
                          {"max_error", s_.fit.max_error},
                          {"max_depth", s_.fit.max_depth},
                          {"max_primitives", s_.fit.max_primitives},
                          {"min_part_aperture_fraction", s_.min_part_aperture_fraction},
                          {"split_gain", s_.fit.split_gain},
                          {"split_planes", s_.fit.split_planes},
                          {"cones", s_.fit.cones},
                          {"aperture_fraction", s_.aperture_fraction},
                          {"cone_fraction", s_.cone_fraction},
                          {"depth_aperture_fraction", s_.depth_aperture_fraction},
                          {"side_angles", s_.side_angles},
                          {"sphere_directions", s_.sphere_directions},
                          {"tilt_deg", s_.tilt * 180.0 / M_PI},
                          {"roll_jitter_deg", s_.roll_jitter * 180.0 / M_PI}}
        .dump();
  }

  std::string stats_json() const override {
    nlohmann::json prims = nlohmann::json::array();
    auto entry = [&](std::size_t i) {
      const auto& p = prims_[i];
      const Eigen::Quaterniond q = geometry::output_quaternion(p.axes);
      return nlohmann::json{
          {"kind", geometry::to_string(p.kind)},
          {"center_m", {p.center.x(), p.center.y(), p.center.z()}},
          {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}},
          {"size_m", {p.size.x(), p.size.y(), p.size.z()}},
          {"fit_error", p.fit_error},
          {"mean_distance_m", p.mean_distance},
          {"area_m2", p.area},
          {"samples", p.samples},
          {"depth", p.depth},
          {"cover", p.cover},
          {"rules", rules_per_prim_.empty() ? 0 : rules_per_prim_[i]}};
    };
    for (std::size_t i = 0; i < dec_.primitives.size(); ++i) prims.push_back(entry(i));
    return nlohmann::json{
        {"primitives", prims},
        {"whole_object", prims_.size() > dec_.primitives.size() ? entry(prims_.size() - 1)
                                                                : nlohmann::json(nullptr)},
        {"samples", dec_.samples},
        {"splits", dec_.splits},
        {"decomposition_complete", dec_.complete},
        {"rules", rules_.size()},
        {"rules_blocked", blocked_},
        {"rules_not_antipodal", poor_},
        {"rules_complete", rules_complete_}}
        .dump();
  }

 protected:
  void do_prepare(const ObjectContext& object, const hand::HandModel& hand, std::uint64_t seed,
                  const Deadline& deadline) override {
    object_ = &object;
    rng_.reseed(seed ^ 0x2545f4914f6cdd1dULL);
    rules_.clear();
    valid_.clear();
    rules_per_prim_.clear();
    cursor_ = 0;
    blocked_ = 0;
    rules_complete_ = true;
    max_width_ = s_.aperture_fraction * hand.max_aperture;
    cos_cone_ = std::cos(s_.cone_fraction * std::atan(hand.friction));
    poor_ = 0;
    depth_cap_ = s_.depth_aperture_fraction * hand.max_aperture;
    half_aperture_ = 0.5 * hand.max_aperture;
    geometry::PrimitiveFitSettings fs = s_.fit;
    fs.min_part_size = s_.min_part_aperture_fraction * hand.max_aperture;
    dec_ = geometry::decompose_into_primitives(object.mesh, fs, seed, deadline);
    preshape_[0] = pick_preshape(hand, {"power_parallel", "power_cylindrical"}, "power_parallel",
                                 type_[0]);  // box
    preshape_[1] = pick_preshape(hand, {"power_cylindrical"}, "power_parallel", type_[1]);
    preshape_[2] =
        pick_preshape(hand, {"power_spherical", "precision_tripod"}, "power_parallel", type_[2]);
    preshape_[3] = preshape_[1];  // cone: as the cylinder
    type_[3] = type_[1];

    // The leaves, then (when the object was split) the whole-object fit as a coarse primitive:
    // its rules compete in the same tiers (a flattened bottle split into two half shells is
    // still one box across its thickness).
    prims_ = dec_.primitives;
    if (dec_.splits > 0) prims_.push_back(dec_.whole);
    std::vector<std::vector<Rule>> per(prims_.size());
    for (std::size_t i = 0; i < prims_.size(); ++i) {
      if (deadline.expired()) {
        rules_complete_ = false;
        break;
      }
      make_rules(static_cast<int>(i), per[i]);
    }
    rules_per_prim_.assign(prims_.size(), 0);
    // Rules failing the friction-cone test go after the others, blocked approach lines last.
    for (auto& list : per) {
      for (auto& r : list) {
        if (deadline.expired()) {
          rules_complete_ = false;
          break;
        }
        const Vec3 tcp = r.start + r.depth * r.approach;
        r.blocked =
            !approach_clear(object, tcp, r.approach, r.closing, half_aperture_, hand.max_aperture);
        if (r.blocked) {
          r.tier = 2 * kTiers, ++blocked_;
        } else if (!antipodal_ok(object, tcp, r.closing, half_aperture_, cos_cone_)) {
          r.tier += kTiers, ++poor_;
        }
      }
    }
    // Best-first order: by tier, the primitives (largest area first) taking turns.
    for (int tier = 0; tier <= 2 * kTiers; ++tier) {
      std::vector<std::size_t> pos(per.size(), 0);
      bool any = true;
      while (any) {
        any = false;
        for (std::size_t i = 0; i < per.size(); ++i) {
          while (pos[i] < per[i].size() && per[i][pos[i]].tier != tier) ++pos[i];
          if (pos[i] < per[i].size()) {
            rules_.push_back(per[i][pos[i]++]);
            ++rules_per_prim_[i];
            any = true;
          }
        }
      }
    }
    for (std::size_t r = 0; r < rules_.size(); ++r)
      if (!rules_[r].blocked) valid_.push_back(r);
    if (valid_.empty())
      for (std::size_t r = 0; r < rules_.size(); ++r) valid_.push_back(r);
  }

  bool do_next(GraspCandidate& c) override {
    if (rules_.empty()) return false;  // no primitive fits the hand: an empty generator
    if (cursor_ < rules_.size()) {
      emit(rules_[cursor_++], c);
      return true;
    }
    // Jitter phase: a random unblocked rule, varied; the first of a few draws whose approach
    // line is clear and whose contacts pass the friction-cone test, else the first clear one.
    Rule r, fallback;
    bool have_fallback = false, good = false;
    for (int k = 0; k < kJitterTries && !good; ++k) {
      r = jittered(rules_[valid_[rng_.uniform_int(valid_.size())]]);
      const Vec3 tcp = r.start + r.depth * r.approach;
      if (!approach_clear(*object_, tcp, r.approach, r.closing, half_aperture_, 2 * half_aperture_))
        continue;
      good = antipodal_ok(*object_, tcp, r.closing, half_aperture_, cos_cone_);
      if (!good && !have_fallback) fallback = r, have_fallback = true;
    }
    emit(good || !have_fallback ? r : fallback, c);
    return true;
  }

 private:
  void emit(const Rule& r, GraspCandidate& c) const {
    const int kind = static_cast<int>(prims_[static_cast<std::size_t>(r.prim)].kind);
    c.grasp_type = type_[kind];
    c.preshape = preshape_[kind];
    c.start_point = r.start;
    c.approach = r.approach;
    c.roll = roll_for_closing(r.approach, r.closing);
    c.depth = r.depth;
  }

  bool fits(double width) const { return width > 0 && width <= max_width_; }
  double depth_for(double half_extent) const { return std::min(half_extent, depth_cap_); }

  void make_rules(int pi, std::vector<Rule>& out) const {
    const FittedPrimitive& p = prims_[static_cast<std::size_t>(pi)];
    Rule base;
    base.prim = pi;
    switch (p.kind) {
      case PrimitiveKind::kBox:
        box_rules(p, base, out);
        break;
      case PrimitiveKind::kCylinder:
      case PrimitiveKind::kCone:
        round_rules(p, base, out);
        break;
      case PrimitiveKind::kSphere:
        sphere_rules(p, base, out);
        break;
    }
    // Tier 2: every rule of tiers 0 and 1 with the hand turned by 180° about the approach (a
    // different hand pose; for asymmetric hands a different grasp).
    const std::size_t n = out.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (out[i].family == Family::kSphere) continue;  // its rolls already cover the circle
      Rule r = out[i];
      r.closing = -r.closing;
      r.tier = 2;
      out.push_back(r);
    }
  }

  // Box: each face approached along its inward normal, closing along each face edge that fits.
  void box_rules(const FittedPrimitive& p, const Rule& base, std::vector<Rule>& out) const {
    for (int k = 0; k < 3; ++k)
      for (const double sign : {1.0, -1.0})
        for (int j = 0; j < 3; ++j) {
          if (j == k || !fits(p.size[j])) continue;
          // The fingers land on the two faces across j: a face cut open by a split (inside
          // the object, where the next part goes on) is no place for a finger.
          if (p.cover[2 * j] < kMinCover || p.cover[2 * j + 1] < kMinCover) continue;
          const int o = 3 - k - j;
          Rule r = base;
          r.family = Family::kBoxFace;
          r.k = k, r.j = j, r.o = o, r.sign = sign;
          r.approach = -sign * p.axes.col(k);
          r.closing = p.axes.col(j);
          r.depth = depth_for(0.5 * p.size[k]);
          const Vec3 face = p.center + sign * 0.5 * p.size[k] * p.axes.col(k);
          for (const double off : {0.0, 0.25, -0.25}) {
            if (off != 0 && std::abs(off) * p.size[o] < kMinOffset) continue;
            r.start = face + off * p.size[o] * p.axes.col(o);
            r.tier = off == 0 ? 0 : 1;
            out.push_back(r);
          }
        }
  }

  // Cylinder or cone: the side at three heights and side_angles angles, the caps that fit, and
  // short parts from the side closing along the axis.
  void round_rules(const FittedPrimitive& p, const Rule& base, std::vector<Rule>& out) const {
    const Vec3 a = p.axis();
    const Vec3 u0 = p.axes.col(0);
    const double h = p.size.z();
    const bool cone = p.kind == PrimitiveKind::kCone;
    auto radius_at = [&](double z) {  // z from the centre along the axis
      if (!cone) return p.size.x();
      return p.size.x() + (p.size.y() - p.size.x()) * (z / h + 0.5);
    };
    for (const double zf : {0.0, 0.3, -0.3}) {
      const double z = zf * h;
      if (zf != 0 && std::abs(z) < kMinOffset) continue;
      const double rz = radius_at(z);
      if (!fits(2 * rz)) continue;
      for (int q = 0; q < s_.side_angles; ++q) {
        const Vec3 out_dir = rotate_about(u0, a, 2 * M_PI * q / s_.side_angles);
        Rule r = base;
        r.family = Family::kSide;
        r.approach = -out_dir;
        r.closing = a.cross(out_dir).normalized();
        r.start = p.center + z * a + rz * out_dir;
        r.depth = depth_for(rz);
        r.tier = zf == 0 ? 0 : 1;
        out.push_back(r);
      }
    }
    for (const double sign : {1.0, -1.0}) {
      const double rc = radius_at(sign * 0.5 * h);
      if (!fits(2 * rc) || p.cover[sign > 0 ? 4 : 5] < kMinCover) continue;  // cut caps
      for (int q = 0; q < 4; ++q) {
        Rule r = base;
        r.family = Family::kCap;
        r.sign = sign;
        r.approach = -sign * a;
        r.closing = rotate_about(u0, a, M_PI / 4 * q);
        r.start = p.center + sign * 0.5 * h * a;
        r.depth = depth_for(0.5 * h);
        r.tier = q == 0 ? 0 : 1;
        out.push_back(r);
      }
    }
    if (fits(h) && p.cover[4] >= kMinCover && p.cover[5] >= kMinCover) {
      // Short parts: from the side, closing along the axis onto both caps.
      const double rm = std::max(p.size.x(), cone ? p.size.y() : 0.0);
      for (int q = 0; q < s_.side_angles; q += 2) {
        const Vec3 out_dir = rotate_about(u0, a, 2 * M_PI * q / s_.side_angles);
        Rule r = base;
        r.family = Family::kAlongAxis;
        r.approach = -out_dir;
        r.closing = a;
        r.start = p.center + radius_at(0) * out_dir;
        r.depth = depth_for(rm);
        r.tier = 1;
        out.push_back(r);
      }
    }
  }

  // Sphere: sphere_directions approaches toward the centre (Fibonacci sphere), rolls 0° and 90°.
  void sphere_rules(const FittedPrimitive& p, const Rule& base, std::vector<Rule>& out) const {
    const double rs = p.size.x();
    if (!fits(2 * rs)) return;
    const double golden = M_PI * (3 - std::sqrt(5.0));
    for (int roll = 0; roll < 2; ++roll)
      for (int q = 0; q < s_.sphere_directions; ++q) {
        const double z = 1 - (2 * q + 1.0) / s_.sphere_directions;
        const double rho = std::sqrt(std::max(0.0, 1 - z * z));
        const Vec3 dir_local(rho * std::cos(golden * q), rho * std::sin(golden * q), z);
        const Vec3 out_dir = p.axes * dir_local;
        Rule r = base;
        r.family = Family::kSphere;
        r.approach = -out_dir;
        r.closing = rotate_about(reference_closing(r.approach), r.approach, roll * M_PI / 2);
        r.start = p.center + rs * out_dir;
        r.depth = depth_for(rs);
        r.tier = roll;
        out.push_back(r);
      }
  }

  Rule jittered(const Rule& base) {
    const FittedPrimitive& p = prims_[static_cast<std::size_t>(base.prim)];
    Rule r = base;
    switch (base.family) {
      case Family::kBoxFace: {
        const Vec3 face = p.center + base.sign * 0.5 * p.size[base.k] * p.axes.col(base.k);
        r.start = face + rng_.uniform(-0.4, 0.4) * p.size[base.o] * p.axes.col(base.o) +
                  rng_.uniform(-0.1, 0.1) * p.size[base.j] * p.axes.col(base.j);
        // Tilt the approach about the closing axis (the fingers stay on their faces).
        r.approach = rotate_about(base.approach, base.closing, rng_.uniform(-s_.tilt, s_.tilt));
        break;
      }
      case Family::kSide:
      case Family::kAlongAxis: {
        const Vec3 a = p.axis();
        const double h = p.size.z();
        const bool cone = p.kind == PrimitiveKind::kCone;
        double z = rng_.uniform(-0.4, 0.4) * h;
        double rz = cone ? p.size.x() + (p.size.y() - p.size.x()) * (z / h + 0.5) : p.size.x();
        if (base.family == Family::kSide && !fits(2 * rz)) {  // keep the rule's height
          z = (base.start - p.center).dot(a);
          rz = cone ? p.size.x() + (p.size.y() - p.size.x()) * (z / h + 0.5) : p.size.x();
        }
        if (base.family == Family::kAlongAxis)
          z = 0, rz = cone ? 0.5 * (p.size.x() + p.size.y()) : rz;
        const Vec3 out_dir = rotate_about(p.axes.col(0), a, rng_.uniform(0, 2 * M_PI));
        r.approach = -out_dir;
        r.closing = base.family == Family::kSide ? Vec3(a.cross(out_dir).normalized()) : a;
        r.start = p.center + z * a + rz * out_dir;
        // Tilt about the closing axis.
        r.approach = rotate_about(r.approach, r.closing, rng_.uniform(-s_.tilt, s_.tilt));
        break;
      }
      case Family::kCap: {
        const Vec3 a = p.axis();
        const double rc =
            p.kind == PrimitiveKind::kCone ? (base.sign > 0 ? p.size.y() : p.size.x()) : p.size.x();
        const Vec3 off = rotate_about(p.axes.col(0), a, rng_.uniform(0, 2 * M_PI));
        r.start = p.center + base.sign * 0.5 * p.size.z() * a + rng_.uniform(0, 0.2) * rc * off;
        r.closing = rotate_about(p.axes.col(0), a, rng_.uniform(0, 2 * M_PI));
        r.approach = rotate_about(base.approach, r.closing, rng_.uniform(-s_.tilt, s_.tilt));
        break;
      }
      case Family::kSphere: {
        Vec3 d(rng_.normal(), rng_.normal(), rng_.normal());
        if (d.norm() < 1e-9) d = Vec3::UnitZ();
        d.normalize();
        r.approach = -d;
        r.start = p.center + p.size.x() * d;
        r.closing =
            rotate_about(reference_closing(r.approach), r.approach, rng_.uniform(0, 2 * M_PI));
        return r;
      }
    }
    // Roll jitter: the closing axis turned about the (new) approach.
    r.closing = r.closing - r.closing.dot(r.approach) * r.approach;
    if (r.closing.norm() < 1e-9) r.closing = reference_closing(r.approach);
    r.closing = rotate_about(r.closing.normalized(), r.approach, rng_.uniform(-s_.roll_jitter, s_.roll_jitter));
    return r;
  }

  static constexpr double kMinOffset = 0.01;  // m: offsets closer than this give no new grasp
  static constexpr double kMinCover = 0.1;    // a face less covered by samples is cut open
  static constexpr int kJitterTries = 6;
  static constexpr int kTiers = 3;  // rule tiers 0..2; +kTiers: not antipodal; 2·kTiers: blocked

  Settings s_;
  const ObjectContext* object_ = nullptr;
  geometry::PrimitiveDecomposition dec_;
  std::vector<FittedPrimitive> prims_;  // rule sources: the leaves, then the whole object
  std::vector<Rule> rules_;
  std::vector<std::size_t> valid_;
  std::vector<int> rules_per_prim_;
  std::string preshape_[4], type_[4];
  std::size_t cursor_ = 0;
  long blocked_ = 0, poor_ = 0;
  double cos_cone_ = 0;
  bool rules_complete_ = true;
  double max_width_ = 0, depth_cap_ = 0, half_aperture_ = 0;
  Rng rng_;
};

}  // namespace

GeneratorFactory primitives_factory() { return generator_factory<Primitives>(); }

}  // namespace pickplan::grasp::detail
