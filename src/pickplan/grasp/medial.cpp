// Medial balls (shrinking ball) and the two medial planners: `medial` (slices of the medial
// axis along the object's principal axes, clustered; symmetry axes and planes per slice) and
// `medial-grid` (grid index over ball centres, PCA of neighbouring centres per ball).
#include "pickplan/grasp/medial.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <unordered_map>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/detail/kernels.hpp"
#include "pickplan/geometry/sampling.hpp"
#include "pickplan/grasp/detail/generators.hpp"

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

MedialBalls compute_medial_balls(const geometry::TriangleMesh& mesh, const geometry::MeshBvh& bvh,
                                 const geometry::RayCaster& rays, const MedialBallSettings& s,
                                 std::uint64_t seed, const Deadline& deadline) {
  if (s.samples < 1) throw InputError("medial balls: samples must be at least 1");
  if (s.max_iterations < 1) throw InputError("medial balls: max_iterations must be at least 1");
  MedialBalls out;
  const auto samples = geometry::sample_surface(mesh, static_cast<std::size_t>(s.samples), seed);
  out.sample_spacing = std::sqrt(mesh.total_area() / s.samples);
  const double diag = std::max(mesh.bounds().diagonal(), 1e-9);
  const double eps = 1e-9 * diag;
  out.balls.reserve(samples.size());
  // Smooth normals at the samples: per triangle corner, the area-weighted mean of the faces
  // around that vertex within 30° of the sample's face (creases stay sharp), interpolated
  // barycentrically. Faceting then no longer tilts the ball (the denoising angle rejects the
  // shrink that the sample's own facet would cause).
  const auto& tris = mesh.triangles();
  std::vector<std::uint32_t> first(mesh.num_vertices() + 1, 0), faces(3 * tris.size());
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) ++first[t[k] + 1];
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) first[v + 1] += first[v];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::uint32_t f = 0; f < tris.size(); ++f)
      for (int k = 0; k < 3; ++k) faces[fill[tris[f][k]]++] = f;
  }
  const double crease = std::cos(30.0 * M_PI / 180.0);
  auto smooth_normal = [&](const geometry::SurfaceSample& smp) {
    const auto& t = tris[smp.triangle];
    const Vec3 nf = mesh.face_normal(smp.triangle);
    const auto bary = geometry::closest_point_on_triangle(smp.point, mesh.vertex(t[0]),
                                                          mesh.vertex(t[1]), mesh.vertex(t[2]))
                          .barycentric;
    Vec3 n = Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      Vec3 nk = Vec3::Zero();
      for (std::uint32_t j = first[t[k]]; j < first[t[k] + 1]; ++j) {
        const Vec3& ng = mesh.face_normal(faces[j]);
        if (ng.dot(nf) >= crease) nk += mesh.face_area(faces[j]) * ng;
      }
      if (nk.norm() > 0) n += bary[k] * nk.normalized();
    }
    return n.norm() > 1e-12 ? Vec3(n.normalized()) : nf;
  };
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (deadline.expired()) {
      out.complete = false;
      break;
    }
    const Vec3 p = samples[i].point;
    const Vec3 m = s.smooth_normals ? Vec3(-smooth_normal(samples[i])) : Vec3(-samples[i].normal);
    geometry::Ray ray;
    ray.origin = p;
    ray.dir = m;
    ray.tmin = 1e-5 * diag;
    const auto hit = rays.intersect(ray);
    // The far side along the inward normal bounds the diameter; a hit that is not an exit
    // (the ray grazing a neighbour) gives no bound.
    const bool exit = hit.hit && hit.normal.dot(m) > 0;
    double r = exit ? 0.5 * hit.t : diag;
    Vec3 q = exit ? hit.point : p;
    bool ok = true;
    for (int it = 0; it < s.max_iterations; ++it) {
      if (it > 0 && deadline.expired()) {  // one query can be slow on round parts
        ok = false;
        out.complete = false;
        break;
      }
      const Vec3 c = p + r * m;
      // Only a point clearly inside the ball shrinks it (relative 1e-4: faceting round-off).
      const auto cp = bvh.closest_point(c, r * (1 - 1e-4));
      if (!cp.found || cp.distance >= r * (1 - 1e-4) - eps) break;
      const Vec3 d = cp.point - p;
      const double denom = 2 * m.dot(d);
      if (!(denom > 0)) {
        ok = false;
        break;
      }
      const double r_new = d.squaredNorm() / denom;
      if (!(r_new < r)) break;
      // Denoising (Ma et al.): a shrink that would make the spokes nearly parallel is caused
      // by surface noise or faceting next to p; keep the previous ball.
      if (s.denoise_angle > 0 && (it > 0 || exit)) {
        const Vec3 cn = p + r_new * m;
        const Vec3 sa = (p - cn).normalized(), sb = (cp.point - cn).normalized();
        if (std::acos(std::clamp(sa.dot(sb), -1.0, 1.0)) < s.denoise_angle) break;
      }
      r = r_new;
      q = cp.point;
      if (r < 1e-6 * diag) {
        ok = false;
        break;
      }
    }
    if (!ok || !std::isfinite(r)) {
      ++out.rejected;
      continue;
    }
    MedialBall b;
    b.center = p + r * m;
    b.radius = r;
    b.touch_a = p;
    b.touch_b = q;
    // Object angle: the widest angle at the centre between p and a touching point — the
    // point that stopped the shrinking, or the surface straight across from p if it lies
    // within touch_tolerance · r of the ball.
    auto angle_to = [&](const Vec3& x) {
      const Vec3 sa = p - b.center, sb = x - b.center;
      const double na = sa.norm(), nb = sb.norm();
      return (na > 0 && nb > 0) ? std::acos(std::clamp(sa.dot(sb) / (na * nb), -1.0, 1.0)) : 0.0;
    };
    b.object_angle = angle_to(q);
    geometry::Ray across;
    across.origin = b.center;
    across.dir = m;  // away from p
    across.tmax = (1 + s.touch_tolerance) * r;
    const auto far = rays.intersect(across);
    if (far.hit && angle_to(far.point) > b.object_angle) {
      b.object_angle = angle_to(far.point);
      b.touch_b = far.point;
    }
    out.balls.push_back(b);
  }
  return out;
}

namespace {

using hand::HandModel;

// Uniform hash grid over points (ball centres).
class PointGrid {
 public:
  PointGrid(const std::vector<Vec3>& pts, double cell) : pts_(pts), cell_(cell) {
    for (std::size_t i = 0; i < pts.size(); ++i)
      map_[geometry::detail::grid_cell(pts[i], 1.0 / cell_)].push_back(i);
  }
  // Indices of points within `radius` of x.
  void within(const Vec3& x, double radius, std::vector<std::size_t>& out) const {
    out.clear();
    const int k = static_cast<int>(std::ceil(radius / cell_));
    const auto c = geometry::detail::grid_cell(x, 1.0 / cell_);
    for (int dx = -k; dx <= k; ++dx)
      for (int dy = -k; dy <= k; ++dy)
        for (int dz = -k; dz <= k; ++dz) {
          const auto it = map_.find(c.offset(dx, dy, dz));
          if (it == map_.end()) continue;
          for (std::size_t i : it->second)
            if ((pts_[i] - x).squaredNorm() <= radius * radius) out.push_back(i);
        }
    std::sort(out.begin(), out.end());  // deterministic order
  }

 private:
  const std::vector<Vec3>& pts_;
  double cell_;
  std::unordered_map<geometry::detail::GridCell, std::vector<std::size_t>,
                     geometry::detail::GridCellHash>
      map_;
};

Vec3 random_perpendicular(const Vec3& d, Rng& rng) {
  const Vec3 u = reference_closing(d);
  const Vec3 v = d.cross(u);
  const double a = rng.uniform(0, 2 * M_PI);
  return std::cos(a) * u + std::sin(a) * v;
}

Vec3 rotate_about(const Vec3& v, const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()) * v;
}

// One grasp site a medial planner found: where, which kind, the directions that define the
// approach family.
struct Site {
  MedialClass kind = MedialClass::kAxis;
  Vec3 center = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();     // kAxis: symmetry axis; planes: the sheet normal
  Vec3 inward = Vec3::UnitX();   // kPlaneRim: in-sheet direction from the rim inward
  Vec3 closing = Vec3::UnitY();  // kPoint, kAxis: along the ball's spokes (across the part)
  Vec3 bend = Vec3::UnitX();     // kAxis: second principal direction of the centres (⟂ axis)
  double radius = 0;
};

// Shared by both medial planners: settings, ball computation, and the candidate stream over
// sites (first round exact directions, later rounds jittered).
class MedialBase : public CandidateGenerator {
 protected:
  using CandidateGenerator::CandidateGenerator;

  MedialBallSettings ball_settings_;
  double min_object_angle_ = 120.0 * M_PI / 180.0;
  double aperture_fraction_ = 0.9;  // skip balls wider than this part of the max aperture
  double min_diameter_ = 0.0;       // m: skip balls thinner than this (surface detail)
  int rounds_ = 64;                 // passes over the sites before the stream ends
  double jitter_ = 30.0 * M_PI / 180.0;

  MedialBalls balls_;
  std::vector<std::size_t> kept_;  // indices into balls_.balls after the angle and size filters
  std::vector<Site> sites_;
  Rng rng_;
  std::size_t cursor_ = 0;
  int round_ = 0;
  const ObjectContext* object_ = nullptr;
  double half_aperture_ = 0, clearance_ = 0;
  static constexpr int kApproachTries = 8;

  nlohmann::json base_settings() const {
    return {{"samples", ball_settings_.samples},
            {"min_object_angle_deg", min_object_angle_ * 180.0 / M_PI},
            {"aperture_fraction", aperture_fraction_},
            {"min_diameter_m", min_diameter_},
            {"rounds", rounds_}};
  }

  void compute_balls(const ObjectContext& object, const HandModel& hand, std::uint64_t seed,
                     const Deadline& deadline) {
    if (!object.solid) {
      throw InputError("planner '" + name() +
                       "' needs a closed, consistently oriented mesh (it computes the medial "
                       "axis of the solid); run `pickplan mesh repair` or use the "
                       "surface-normal or antipodal planner");
    }
    balls_ =
        compute_medial_balls(object.mesh, object.bvh, object.rays, ball_settings_, seed, deadline);
    kept_.clear();
    const double max_d = aperture_fraction_ * hand.max_aperture;
    for (std::size_t i = 0; i < balls_.balls.size(); ++i) {
      const auto& b = balls_.balls[i];
      if (b.object_angle < min_object_angle_) continue;
      if (2 * b.radius > max_d || 2 * b.radius < min_diameter_) continue;
      kept_.push_back(i);
    }
    sites_.clear();
    object_ = &object;
    half_aperture_ = 0.5 * hand.max_aperture;
    clearance_ = hand.max_aperture;
    rng_.reseed(seed ^ 0x5bd1e995ULL);
    cursor_ = 0;
    round_ = 0;
  }

  void shuffle_sites() {
    for (std::size_t i = sites_.size(); i > 1; --i) {
      std::swap(sites_[i - 1], sites_[rng_.uniform_int(i)]);
    }
  }

  // Approach and closing directions for a site; `exact` = the site's own directions,
  // otherwise jittered about the site's axis.
  void propose(const Site& s, bool exact, Vec3& approach, Vec3& closing) {
    const double turn = exact ? 0.0 : rng_.uniform(-jitter_, jitter_);
    switch (s.kind) {
      case MedialClass::kPoint:
        // Close along the spokes (tilted by up to the jitter angle), approach around them.
        closing = exact ? s.closing
                        : rotate_about(s.closing, random_perpendicular(s.closing, rng_), turn);
        approach = random_perpendicular(closing, rng_);
        break;
      case MedialClass::kAxis: {
        // Close across the axis (along the ball's spokes first; later rounds turn the hand
        // about the axis by up to ±90°: round bars and handles hold from every side, and a
        // turned hand clears what lies beside them), approach perpendicular to both.
        if (exact) {
          closing = s.closing;
        } else {
          // A spoke, or the bend's normal or binormal (a curved handle holds best when closed
          // along the normal of the plane it bends in), turned by up to ±jitter/3.
          const double pick = rng_.uniform();
          const Vec3 base = pick < 1.0 / 3   ? s.closing
                            : pick < 2.0 / 3 ? s.bend
                                             : s.axis.cross(s.bend);
          closing = rotate_about(base, s.axis, turn / 3);
        }
        approach = s.axis.cross(closing).normalized();
        if (rng_.uniform() < 0.5) approach = -approach;
        break;
      }
      case MedialClass::kPlaneRim:
        closing = s.axis;
        approach = rotate_about(s.inward, s.axis, turn);
        break;
      case MedialClass::kPlaneInside:
        approach = rng_.uniform() < 0.5 ? s.axis : Vec3(-s.axis);
        closing = random_perpendicular(s.axis, rng_);
        break;
    }
  }

  bool do_next(GraspCandidate& c) override {
    if (sites_.empty() || round_ >= rounds_) return false;
    const Site& s = sites_[cursor_];
    c.start_point = s.center;
    c.preshape = "open";
    // Rims: put the TCP a ball radius past the rim ball so the fingers overlap the part.
    c.depth = s.kind == MedialClass::kPlaneRim ? s.radius : 0.0;
    if (round_ > 0) {
      // Later rounds also move along the feature: along the axis or the rim (up to one sample
      // spacing) and deeper from the rim (up to one ball radius), so revisits are new grasps.
      const double h = balls_.sample_spacing;
      if (s.kind == MedialClass::kAxis) c.start_point += rng_.uniform(-h, h) * s.axis;
      if (s.kind == MedialClass::kPlaneRim) {
        c.depth += rng_.uniform(0, 1) * s.radius;
        const Vec3 along_rim = s.axis.cross(s.inward);
        if (along_rim.norm() > 1e-9) c.start_point += rng_.uniform(-h, h) * along_rim.normalized();
      }
    }
    static constexpr const char* kTypes[] = {"precision_sphere", "power_cylindrical",
                                             "power_parallel", "precision_pinch"};
    c.grasp_type = kTypes[static_cast<int>(s.kind)];
    Vec3 approach, closing;
    for (int k = 0; k < kApproachTries; ++k) {
      propose(s, round_ == 0 && k == 0, approach, closing);
      if (detail::approach_clear(*object_, s.center + c.depth * approach, approach, closing,
                                 half_aperture_, clearance_))
        break;
    }
    c.approach = approach;
    c.roll = roll_for_closing(approach, closing);
    if (++cursor_ >= sites_.size()) {
      cursor_ = 0;
      ++round_;
    }
    return true;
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
                          {"sites_plane_inside", counts[3]}}
        .dump();
  }
};

// Eigen-decomposition of the covariance of points, eigenvalues descending.
struct Pca {
  Eigen::Vector3d values = Eigen::Vector3d::Zero();
  Eigen::Matrix3d vectors = Eigen::Matrix3d::Identity();  // columns, matching values
  Vec3 mean = Vec3::Zero();
};
template <class Get>
Pca pca(std::size_t n, Get&& get) {
  Pca r;
  if (n == 0) return r;
  for (std::size_t i = 0; i < n; ++i) r.mean += get(i);
  r.mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = get(i) - r.mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  for (int k = 0; k < 3; ++k) {
    r.values[k] = std::max(0.0, es.eigenvalues()[2 - k]);
    r.vectors.col(k) = es.eigenvectors().col(2 - k);
  }
  return r;
}

// Unit direction between a ball's two touching points (the closing direction across it).
Vec3 spoke_axis(const MedialBall& b) {
  const Vec3 d = b.touch_a - b.touch_b;
  if (d.norm() > 1e-12) return d.normalized();
  const Vec3 s = b.touch_a - b.center;
  return s.norm() > 1e-12 ? Vec3(s.normalized()) : Vec3::UnitY();
}

// The part of v perpendicular to axis, unit (any perpendicular when v is parallel to it).
Vec3 perpendicular_part(const Vec3& v, const Vec3& axis) {
  const Vec3 w = v - v.dot(axis) * axis;
  return w.norm() > 1e-9 ? Vec3(w.normalized()) : reference_closing(axis);
}

// Sheet normal from the spokes of the balls (sign-aligned mean of their unit spokes).
Vec3 spoke_normal(const std::vector<MedialBall>& balls, const std::vector<std::size_t>& idx,
                  const Vec3& fallback) {
  Vec3 sum = Vec3::Zero();
  for (std::size_t i : idx) {
    Vec3 s = spoke_axis(balls[i]);
    if (sum.dot(s) < 0) s = -s;
    sum += s;
  }
  return sum.norm() > 1e-12 ? Vec3(sum.normalized()) : fallback;
}

/// medial-grid: a grid index over the kept ball centres; per ball the PCA of the centres within
/// max(3 · sample spacing, its radius): spread below point_spread · r → point; λ2/λ1 below
/// axis_ratio → symmetry axis (approach perpendicular to it, closing across it); else a sheet
/// with normal = the ball's spoke, rim when the neighbours' centroid is offset in the sheet by
/// more than rim_offset · the neighbourhood radius (approach from the rim inward, closing along
/// the sheet normal), else inside (approach along the normal; only when plane_inside is on).
class MedialGrid final : public MedialBase {
 public:
  MedialGrid() : MedialBase("medial-grid") {}
  std::string settings_json() const override {
    auto j = base_settings();
    j["neighbour_spacings"] = neighbour_spacings_;
    j["axis_ratio"] = axis_ratio_;
    j["point_spread"] = point_spread_;
    j["rim_offset"] = rim_offset_;
    j["plane_inside"] = plane_inside_;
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
    const double base_radius = neighbour_spacings_ * balls_.sample_spacing;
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
      if (nb.size() < 3 || std::sqrt(p.values[0]) < point_spread_ * b.radius) {
        s.kind = MedialClass::kPoint;
      } else if (p.values[1] < axis_ratio_ * p.values[0]) {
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
        if (off.norm() > rim_offset_ * rad) {
          s.kind = MedialClass::kPlaneRim;
          s.inward = off.normalized();
        } else {
          s.kind = MedialClass::kPlaneInside;
          if (!plane_inside_) continue;
        }
      }
      sites_.push_back(s);
    }
    shuffle_sites();
  }

 private:
  double neighbour_spacings_ = 3.0;
  double axis_ratio_ = 0.15;
  double point_spread_ = 0.2;
  double rim_offset_ = 0.25;
  bool plane_inside_ = false;
};

/// medial: the kept balls sliced along the object's three principal axes (slab thickness
/// 2 × sample spacing), each slice's centres clustered (single linkage at 2.5 × spacing);
/// a compact cluster is where a symmetry axis crosses the slice (approach within the slice,
/// closing across the axis), an elongated one is the trace of a symmetry plane: its two ends are
/// rims (approach from the end inward along the trace), its middle is approached along the
/// slicing axis; the closing direction (hand roll) is the sheet normal from the balls' spokes.
class Medial final : public MedialBase {
 public:
  Medial() : MedialBase("medial") {}
  std::string settings_json() const override {
    auto j = base_settings();
    j["slice_spacings"] = slice_spacings_;
    j["link_spacings"] = link_spacings_;
    j["compact_spread"] = compact_spread_;
    return j.dump();
  }

 protected:
  void do_prepare(const ObjectContext& object, const HandModel& hand, std::uint64_t seed,
                  const Deadline& deadline) override {
    compute_balls(object, hand, seed, deadline);
    const auto& balls = balls_.balls;
    // Principal axes of the kept centres: the directions to slice along.
    const Pca axes = pca(kept_.size(), [&](std::size_t i) { return Vec3(balls[kept_[i]].center); });
    const double h = slice_spacings_ * balls_.sample_spacing;
    const double link = link_spacings_ * balls_.sample_spacing;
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
    shuffle_sites();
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
    if (std::sqrt(p.values[0]) < compact_spread_ * std::max(r_mean, balls_.sample_spacing)) {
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

  double slice_spacings_ = 2.0;
  double link_spacings_ = 2.5;
  double compact_spread_ = 0.5;
};

}  // namespace

namespace detail {
std::unique_ptr<CandidateGenerator> make_medial() { return std::make_unique<Medial>(); }
std::unique_ptr<CandidateGenerator> make_medial_grid() { return std::make_unique<MedialGrid>(); }
}  // namespace detail

}  // namespace pickplan::grasp
