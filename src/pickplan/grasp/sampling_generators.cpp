// surface-normal and antipodal candidate generators.
#include <cmath>
#include <nlohmann/json.hpp>

#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/sampling.hpp"
#include "pickplan/grasp/detail/generators.hpp"
#include "pickplan/grasp/generator_settings.hpp"

namespace pickplan::grasp::detail {

bool approach_clear(const ObjectContext& object, const Vec3& centre, const Vec3& approach,
                    const Vec3& closing, double half_width, double clearance) {
  const double tip = 0.01;  // start the finger rays this far past the TCP (fingertips)
  geometry::Ray ray;
  ray.dir = -approach;
  ray.tmin = 0;
  ray.tmax = clearance + tip;
  for (const double side : {-1.0, 1.0}) {
    ray.origin = centre + side * half_width * closing + tip * approach;
    if (object.rays.occluded(ray)) return false;
  }
  // The centre ray: leave the part the TCP sits in, then nothing may follow.
  ray.origin = centre;
  ray.tmax = clearance;
  const auto exit = object.rays.intersect(ray);
  if (!exit.hit) return true;
  ray.origin = exit.point;
  ray.tmin = 1e-6 * std::max(1e-3, object.mesh.bounds().diagonal());
  ray.tmax = clearance;
  return !object.rays.occluded(ray);
}

Vec3 random_perpendicular(const Vec3& d, Rng& rng) {
  const Vec3 u = reference_closing(d);
  const Vec3 v = d.cross(u);
  const double a = rng.uniform(0, 2 * M_PI);
  return std::cos(a) * u + std::sin(a) * v;
}

namespace {

// An endless, seeded stream of area-weighted surface samples, drawn in batches.
class SampleStream {
 public:
  void reset(const geometry::TriangleMesh* mesh, std::uint64_t seed) {
    mesh_ = mesh;
    seed_ = seed;
    batch_ = 0;
    pos_ = 0;
    buf_.clear();
  }
  const geometry::SurfaceSample& next() {
    if (pos_ >= buf_.size()) {
      buf_ = geometry::sample_surface(*mesh_, kBatch, seed_ ^ (0x9e3779b97f4a7c15ULL * ++batch_));
      pos_ = 0;
    }
    return buf_[pos_++];
  }

 private:
  static constexpr std::size_t kBatch = 512;
  const geometry::TriangleMesh* mesh_ = nullptr;
  std::uint64_t seed_ = 0, batch_ = 0;
  std::size_t pos_ = 0;
  std::vector<geometry::SurfaceSample> buf_;
};

// A unit vector within `half_angle` of `axis`, uniform over the spherical cap.
Vec3 random_in_cone(const Vec3& axis, double half_angle, Rng& rng) {
  const double cos_max = std::cos(half_angle);
  const double z = rng.uniform(cos_max, 1.0);
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  const Vec3 u = random_perpendicular(axis, rng);
  return (z * axis + s * u).normalized();
}

/// surface-normal: a random surface point, the approach along its inward normal, a random roll
/// (Berenson et al.; Simox GraspStudio's generic approach planner).
class SurfaceNormal final : public CandidateGenerator {
 public:
  using Settings = SurfaceNormalSettings;
  explicit SurfaceNormal(const Settings& s) : CandidateGenerator("surface-normal"), s_(s) {
    check_finite("surface-normal", "depth", s.depth);
  }
  std::string settings_json() const override {
    return nlohmann::json{{"depth_m", s_.depth}}.dump();
  }

 protected:
  void do_prepare(const ObjectContext& object, const hand::HandModel&, std::uint64_t seed,
                  const Deadline&) override {
    samples_.reset(&object.mesh, seed);
    rng_.reseed(seed);
  }
  bool do_next(GraspCandidate& c) override {
    const auto& s = samples_.next();
    c.grasp_type = "power_parallel";
    c.start_point = s.point;
    c.approach = -s.normal;
    c.roll = rng_.uniform(0, 2 * M_PI);
    c.preshape.clear();  // the hand's default
    c.depth = s_.depth;
    return true;
  }

 private:
  Settings s_;
  SampleStream samples_;
  Rng rng_;
};

/// antipodal (Dex-Net style): a random surface point p1, a closing direction d inside its
/// friction cone, a ray along d to the far side p2; kept when d lies inside p2's friction cone
/// as well and |p2 - p1| fits the hand; the TCP at the midpoint, closing along d, the approach a
/// random direction perpendicular to d.
class Antipodal final : public CandidateGenerator {
 public:
  using Settings = AntipodalSettings;
  explicit Antipodal(const Settings& s) : CandidateGenerator("antipodal"), s_(s) {
    check_positive("antipodal", "cone_fraction", s.cone_fraction);
    check_positive("antipodal", "aperture_fraction", s.aperture_fraction);
    check_positive("antipodal", "max_attempts", s.max_attempts);
  }
  std::string settings_json() const override {
    return nlohmann::json{{"cone_fraction", s_.cone_fraction},
                          {"aperture_fraction", s_.aperture_fraction},
                          {"respect_closed_aperture", s_.respect_closed_aperture},
                          {"max_attempts", s_.max_attempts}}
        .dump();
  }
  std::string stats_json() const override {
    return nlohmann::json{{"narrow_pairs", narrow_pairs_}}.dump();
  }

 protected:
  void do_prepare(const ObjectContext& object, const hand::HandModel& hand, std::uint64_t seed,
                  const Deadline&) override {
    object_ = &object;
    narrow_pairs_ = false;
    samples_.reset(&object.mesh, seed);
    rng_.reseed(seed);
    half_angle_ = s_.cone_fraction * std::atan(hand.friction);
    max_width_ = s_.aperture_fraction * hand.max_aperture;
    min_width_ = s_.respect_closed_aperture ? hand::closed_aperture(hand) : 0.0;
    half_aperture_ = 0.5 * hand.max_aperture;
    clearance_ = hand.max_aperture;
  }
  bool do_next(GraspCandidate& c) override {
    if (next_pair(c)) return true;
    // No pair as wide as the closed jaw: the narrower ones after all (the pads may still
    // close on wider surfaces beside them).
    if (min_width_ > 0) {
      min_width_ = 0;
      narrow_pairs_ = true;
      return next_pair(c);
    }
    return false;
  }

 private:
  bool next_pair(GraspCandidate& c) {
    const double eps = 1e-6 * std::max(1e-3, object_->mesh.bounds().diagonal());
    for (int attempt = 0; attempt < s_.max_attempts; ++attempt) {
      const auto& s = samples_.next();
      const Vec3 d = random_in_cone(-s.normal, half_angle_, rng_);
      geometry::Ray ray;
      ray.origin = s.point;
      ray.dir = d;
      ray.tmin = eps;
      ray.tmax = max_width_;
      const auto hit = object_->rays.intersect(ray);
      if (!hit.hit || hit.t < std::max(10 * eps, min_width_)) continue;
      // At the exit point the finger pushes along -d; its cone is around the inward normal.
      if (hit.normal.dot(d) < std::cos(half_angle_)) continue;
      c.grasp_type = "precision_pinch";
      c.start_point = 0.5 * (s.point + hit.point);
      for (int k = 0; k < kApproachTries; ++k) {
        c.approach = random_perpendicular(d, rng_);
        if (approach_clear(*object_, c.start_point, c.approach, d, half_aperture_, clearance_))
          break;
      }
      c.roll = roll_for_closing(c.approach, d);
      c.preshape.clear();  // the hand's default
      c.depth = 0;
      return true;
    }
    return false;  // no antipodal pair in max_attempts tries: the object does not fit the hand
  }

  Settings s_;
  bool narrow_pairs_ = false;  // the closed-aperture filter found nothing and was dropped
  const ObjectContext* object_ = nullptr;
  double half_angle_ = 0, max_width_ = 0, min_width_ = 0, half_aperture_ = 0, clearance_ = 0;
  static constexpr int kApproachTries = 8;  // approach directions tried for free space
  SampleStream samples_;
  Rng rng_;
};

}  // namespace

GeneratorFactory surface_normal_factory() { return generator_factory<SurfaceNormal>(); }
GeneratorFactory antipodal_factory() { return generator_factory<Antipodal>(); }

}  // namespace pickplan::grasp::detail
