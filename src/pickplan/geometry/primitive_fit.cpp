// Primitive fits (sphere, cylinder, cone, box) to surface samples and the recursive
// plane-split decomposition. See primitive_fit.hpp for the scheme.
#include "pickplan/geometry/primitive_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "pickplan/core/error.hpp"

namespace pickplan::geometry {

const char* to_string(PrimitiveKind k) {
  switch (k) {
    case PrimitiveKind::kBox:
      return "box";
    case PrimitiveKind::kCylinder:
      return "cylinder";
    case PrimitiveKind::kSphere:
      return "sphere";
    case PrimitiveKind::kCone:
      return "cone";
  }
  return "?";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A round fit (sphere, cylinder, cone) must be seen from around its centre / axis: the mean of
// the unit directions from the centre (sphere) or from the axis (cylinder, cone) to the samples
// is 0 for a full surface, 0.5 for a hemisphere, 2/π = 0.64 for half a cylinder and near 1 for
// a shallow arc or cap. Above this bound the samples are a sheet (an open, curved shell) and
// the round primitive a fiction: no fit.
constexpr double kMaxOneSided = 0.75;
// A split child whose mean normal component along the cut axis exceeds this is a peel.
constexpr double kMaxPeel = 0.5;

// Squared distance from (x, y) to the segment (ax, ay)-(bx, by) in 2-d (std::hypot is slow:
// the fits call this for every sample of every trial).
double segment_distance2(double x, double y, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((x - ax) * dx + (y - ay) * dy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double ex = x - (ax + t * dx), ey = y - (ay + t * dy);
  return ex * ex + ey * ey;
}
double segment_distance(double x, double y, double ax, double ay, double bx, double by) {
  return std::sqrt(segment_distance2(x, y, ax, ay, bx, by));
}

// Right-handed orthonormal frame from a matrix whose first two columns are (nearly) unit and
// orthogonal.
Eigen::Matrix3d right_handed(const Eigen::Matrix3d& m) {
  Eigen::Matrix3d r;
  r.col(0) = m.col(0).normalized();
  Vec3 y = m.col(1) - m.col(1).dot(r.col(0)) * r.col(0);
  if (y.norm() < 1e-9) y = r.col(0).unitOrthogonal();
  r.col(1) = y.normalized();
  r.col(2) = r.col(0).cross(r.col(1));
  return r;
}

// Eigenvectors of a symmetric matrix as columns, eigenvalues descending.
Eigen::Matrix3d eigen_desc(const Eigen::Matrix3d& m, Vec3* values = nullptr) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
  Eigen::Matrix3d v;
  for (int k = 0; k < 3; ++k) {
    v.col(k) = es.eigenvectors().col(2 - k);
    if (values != nullptr) (*values)[k] = es.eigenvalues()[2 - k];
  }
  return right_handed(v);
}

Vec3 centroid(std::span<const SurfaceSample> s) {
  Vec3 m = Vec3::Zero();
  for (const auto& x : s) m += x.point;
  return s.empty() ? m : Vec3(m / static_cast<double>(s.size()));
}

// Principal axes of the points (columns, descending variance) and the RMS radius.
Eigen::Matrix3d point_axes(std::span<const SurfaceSample> s, const Vec3& m, double* rms) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : s) {
    const Vec3 d = x.point - m;
    cov += d * d.transpose();
  }
  cov /= std::max<double>(1, static_cast<double>(s.size()));
  if (rms != nullptr) *rms = std::sqrt(std::max(0.0, cov.trace()));
  return eigen_desc(cov);
}

// Eigenvectors of Σ n nᵀ (descending).
Eigen::Matrix3d normal_axes(std::span<const SurfaceSample> s) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const auto& x : s) m += x.normal * x.normal.transpose();
  return eigen_desc(m);
}

// Half the primitive's smallest dimension: the farthest a point inside it can be from its
// surface (the scale of the relative fit error).
double half_thickness(const FittedPrimitive& p) {
  switch (p.kind) {
    case PrimitiveKind::kBox:
      return 0.5 * p.size.minCoeff();
    case PrimitiveKind::kSphere:
      return p.size.x();
    case PrimitiveKind::kCylinder:
      return std::min(p.size.x(), 0.5 * p.size.z());
    case PrimitiveKind::kCone:
      return std::min(std::max(p.size.x(), p.size.y()), 0.5 * p.size.z());
  }
  return 0;
}

// Mean distance and relative error of a primitive over the samples (fills the fields).
void score(FittedPrimitive& p, std::span<const SurfaceSample> s, double rms) {
  double sum = 0;
  for (const auto& x : s) sum += p.distance(x.point);
  p.samples = static_cast<int>(s.size());
  p.mean_distance = s.empty() ? kInf : sum / static_cast<double>(s.size());
  const double scale = std::max(half_thickness(p), 1e-3 * rms);
  p.fit_error = scale > 0 && std::isfinite(p.mean_distance) ? p.mean_distance / scale : kInf;
  if (!std::isfinite(p.fit_error)) p.fit_error = kInf, p.mean_distance = kInf;
}

FittedPrimitive failed(PrimitiveKind k) {
  FittedPrimitive p;
  p.kind = k;
  p.fit_error = kInf;
  p.mean_distance = kInf;
  return p;
}

// Least-squares circle (Kåsa) of 2-d points: x² + y² + D x + E y + F = 0.
bool fit_circle(const std::vector<Eigen::Vector2d>& pts, Eigen::Vector2d& c, double& r) {
  if (pts.size() < 3) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Vec3 b = Vec3::Zero();
  for (const auto& p : pts) {
    const Vec3 row(p.x(), p.y(), 1.0);
    A += row * row.transpose();
    b -= row * p.squaredNorm();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success) return false;
  const Vec3 x = ldlt.solve(b);
  if (!x.allFinite()) return false;
  c = Eigen::Vector2d(-0.5 * x[0], -0.5 * x[1]);
  const double r2 = c.squaredNorm() - x[2];
  if (!(r2 > 0)) return false;
  r = std::sqrt(r2);
  return true;
}

// Candidate axes for cylinders and cones: principal axes of the points and the eigenvectors
// of the normals' scatter, near-duplicates (within 3°) dropped. `quick`: the longest principal
// axis and the three normal axes only.
std::vector<Vec3> axis_candidates(std::span<const SurfaceSample> s, const Vec3& m, bool quick) {
  const Eigen::Matrix3d pa = point_axes(s, m, nullptr);
  const Eigen::Matrix3d na = normal_axes(s);
  std::vector<Vec3> out;
  auto add = [&](const Vec3& a) {
    for (const auto& b : out)
      if (std::abs(a.dot(b)) > std::cos(3.0 * M_PI / 180.0)) return;
    out.push_back(a.normalized());
  };
  for (int k = 0; k < 3; ++k) add(na.col(k));
  add(pa.col(0));
  if (!quick) {
    add(pa.col(1));
    add(pa.col(2));
  }
  return out;
}

// Cylinder (cone = false) or frustum (cone = true) around `axis`.
FittedPrimitive fit_round(std::span<const SurfaceSample> s, const Vec3& m, const Vec3& axis,
                          bool cone, double rms) {
  const PrimitiveKind kind = cone ? PrimitiveKind::kCone : PrimitiveKind::kCylinder;
  const double side_limit = cone ? 0.95 : 0.3;  // |n·a| below: a side sample
  // Refine the axis: a cylinder's side normals are perpendicular to it, a cone's make one
  // angle with it, so it is the direction of least variance of the side normals.
  Vec3 a = axis.normalized();
  for (int it = 0; it < 3; ++it) {
    Vec3 mean = Vec3::Zero();
    int count = 0;
    for (const auto& x : s)
      if (std::abs(x.normal.dot(a)) < side_limit) mean += x.normal, ++count;
    if (count < 6) break;
    mean /= count;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& x : s) {
      if (std::abs(x.normal.dot(a)) >= side_limit) continue;
      const Vec3 d = x.normal - mean;
      cov += d * d.transpose();
    }
    Vec3 values;
    const Vec3 least = eigen_desc(cov, &values).col(2);
    // Only a clear null direction (the side normals spread in two directions) is an axis.
    if (!(values[2] < 0.2 * values[1]) || std::abs(least.dot(a)) < std::cos(20.0 * M_PI / 180.0))
      break;
    a = least.dot(a) > 0 ? least : Vec3(-least);
  }
  const Vec3 u = a.unitOrthogonal(), v = a.cross(u);
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(s.size());
  double zmin = kInf, zmax = -kInf;
  for (const auto& x : s) {
    const Vec3 d = x.point - m;
    const double z = d.dot(a);
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
    if (std::abs(x.normal.dot(a)) < side_limit) pts.emplace_back(d.dot(u), d.dot(v));
  }
  if (pts.size() < 6 || !(zmax > zmin)) return failed(kind);
  Eigen::Vector2d c;
  double r = 0;
  if (!fit_circle(pts, c, r)) return failed(kind);
  {
    Eigen::Vector2d mean_dir = Eigen::Vector2d::Zero();
    for (const auto& q : pts) {
      const Eigen::Vector2d d = q - c;
      if (d.norm() > 0) mean_dir += d.normalized();
    }
    if (mean_dir.norm() > kMaxOneSided * static_cast<double>(pts.size())) return failed(kind);
  }
  FittedPrimitive p;
  p.kind = kind;
  p.center = m + c.x() * u + c.y() * v + 0.5 * (zmin + zmax) * a;
  p.axes.col(0) = u;
  p.axes.col(1) = v;
  p.axes.col(2) = a;
  const double h = zmax - zmin;
  if (!cone) {
    p.size = Vec3(r, r, h);
  } else {
    // ρ = α + β z over the side samples (z from the frustum's centre).
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (const auto& x : s) {
      if (std::abs(x.normal.dot(a)) >= side_limit) continue;
      const Vec3 d = x.point - p.center;
      const double z = d.dot(a);
      const double rho = (d - z * a).norm();
      const Eigen::Vector2d row(1.0, z);
      A += row * row.transpose();
      b += row * rho;
    }
    const Eigen::LDLT<Eigen::Matrix2d> ldlt(A);
    const Eigen::Vector2d ab = ldlt.solve(b);
    if (ldlt.info() != Eigen::Success || !ab.allFinite()) return failed(kind);
    const double r0 = std::max(0.0, ab[0] - 0.5 * h * ab[1]);
    const double r1 = std::max(0.0, ab[0] + 0.5 * h * ab[1]);
    if (!(std::max(r0, r1) > 0)) return failed(kind);
    p.size = Vec3(r0, r1, h);
  }
  score(p, s, rms);
  return p;
}

FittedPrimitive best_round(std::span<const SurfaceSample> s, bool cone, bool quick) {
  if (s.size() < 4) return failed(cone ? PrimitiveKind::kCone : PrimitiveKind::kCylinder);
  const Vec3 m = centroid(s);
  double rms = 0;
  (void)point_axes(s, m, &rms);
  FittedPrimitive best = failed(cone ? PrimitiveKind::kCone : PrimitiveKind::kCylinder);
  for (const Vec3& a : axis_candidates(s, m, quick)) {
    const FittedPrimitive p = fit_round(s, m, a, cone, rms);
    if (p.mean_distance < best.mean_distance) best = p;
  }
  return best;
}

FittedPrimitive box_in_frames(std::span<const SurfaceSample> s,
                              std::span<const Eigen::Matrix3d> frames, bool turn) {
  if (s.size() < 4) return failed(PrimitiveKind::kBox);
  const Vec3 m = centroid(s);
  double rms = 0;
  std::vector<Eigen::Matrix3d> bases;
  bases.push_back(point_axes(s, m, &rms));
  bases.push_back(normal_axes(s));
  for (const auto& f : frames) bases.push_back(right_handed(f));
  double diag = 0;
  {
    Aabb box;
    for (const auto& x : s) box.extend(x.point);
    diag = box.diagonal();
  }
  const double eps = 1e-6 * std::max(diag, 1e-12);
  double best_volume = kInf;
  Eigen::Matrix3d best_axes = bases.front();
  Vec3 best_lo = Vec3::Zero(), best_hi = Vec3::Zero();
  auto try_frame = [&](const Eigen::Matrix3d& R) {
    Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
    for (const auto& x : s) {
      const Vec3 q = R.transpose() * (x.point - m);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const Vec3 ext = hi - lo;
    const double vol = (ext.x() + eps) * (ext.y() + eps) * (ext.z() + eps);
    if (vol < best_volume * (1 - 1e-9)) {
      best_volume = vol;
      best_axes = R;
      best_lo = lo;
      best_hi = hi;
    }
  };
  for (const auto& B : bases) {
    try_frame(B);
    if (!turn) continue;
    for (int ax = 0; ax < 3; ++ax)
      for (int k = 1; k < 6; ++k) {
        const Eigen::Matrix3d R =
            Eigen::AngleAxisd(k * 15.0 * M_PI / 180.0, B.col(ax)).toRotationMatrix() * B;
        try_frame(R);
      }
  }
  FittedPrimitive p;
  p.kind = PrimitiveKind::kBox;
  p.axes = best_axes;
  p.center = m + best_axes * (0.5 * (best_lo + best_hi));
  p.size = best_hi - best_lo;
  score(p, s, rms);
  return p;
}

FittedPrimitive best_fit(std::span<const SurfaceSample> s, const PrimitiveFitSettings& st,
                         std::span<const Eigen::Matrix3d> frames, bool quick) {
  // Kinds compete on the mean distance (the same samples, so comparable).
  FittedPrimitive best = box_in_frames(s, frames, !quick);
  const FittedPrimitive cyl = best_round(s, false, quick);
  if (cyl.mean_distance < best.mean_distance) best = cyl;
  const FittedPrimitive sph = fit_sphere(s);
  if (sph.mean_distance < best.mean_distance) best = sph;
  if (st.cones && !quick) {
    const FittedPrimitive cone = best_round(s, true, false);
    if (cone.mean_distance < best.mean_distance &&
        cone.mean_distance < st.cone_gain * cyl.mean_distance)
      best = cone;
  }
  return best;
}

// Fills p.cover: each sample within half the thickness of the surface counts toward its nearest
// face (a face cut open by a split gets none: the samples next to it lie on the other faces).
void fill_cover(FittedPrimitive& p, std::span<const SurfaceSample> s, double area_per_sample) {
  std::array<double, 6> area = {0, 0, 0, 0, 0, 0};
  const double tol = std::max(half_thickness(p), 1e-9);  // any sample in or near the part
  for (const auto& x : s) {
    const Vec3 q = p.axes.transpose() * (x.point - p.center);
    int face = -1;
    double best = tol;
    if (p.kind == PrimitiveKind::kBox) {
      for (int k = 0; k < 3; ++k)
        for (int side = 0; side < 2; ++side) {
          const double d = std::abs(q[k] - (side == 0 ? 0.5 : -0.5) * p.size[k]);
          if (d <= best) best = d, face = 2 * k + side;
        }
    } else if (p.kind == PrimitiveKind::kCylinder || p.kind == PrimitiveKind::kCone) {
      const double rho = std::sqrt(q.x() * q.x() + q.y() * q.y()), h = 0.5 * p.size.z();
      const double r0 = p.size.x(), r1 = p.kind == PrimitiveKind::kCone ? p.size.y() : r0;
      const double side = segment_distance(rho, q.z(), r0, -h, r1, h);
      const double top = std::abs(q.z() - h), bottom = std::abs(q.z() + h);
      if (top <= best && top < side) best = top, face = 4;
      if (bottom <= best && bottom < side) best = bottom, face = 5;
    }
    if (face >= 0) area[static_cast<std::size_t>(face)] += area_per_sample;
  }
  for (int f = 0; f < 6; ++f) {
    double face_area = 1;
    if (p.kind == PrimitiveKind::kBox) {
      const int k = f / 2;
      face_area = p.size[(k + 1) % 3] * p.size[(k + 2) % 3];
    } else if (f >= 4 && (p.kind == PrimitiveKind::kCylinder || p.kind == PrimitiveKind::kCone)) {
      const double r =
          f == 4 ? (p.kind == PrimitiveKind::kCone ? p.size.y() : p.size.x()) : p.size.x();
      face_area = M_PI * r * r;
    } else {
      p.cover[static_cast<std::size_t>(f)] = 1;
      continue;
    }
    p.cover[static_cast<std::size_t>(f)] =
        face_area > 0 ? std::min(1.0, area[static_cast<std::size_t>(f)] / face_area) : 0.0;
  }
}

}  // namespace

double FittedPrimitive::distance(const Vec3& p) const {
  const Vec3 q = axes.transpose() * (p - center);
  switch (kind) {
    case PrimitiveKind::kBox: {
      const Vec3 h = 0.5 * size;
      const Vec3 d = q.cwiseAbs() - h;
      if ((d.array() <= 0).all()) return -d.maxCoeff();
      return d.cwiseMax(0.0).norm();
    }
    case PrimitiveKind::kSphere:
      return std::abs(q.norm() - size.x());
    case PrimitiveKind::kCylinder:
    case PrimitiveKind::kCone: {
      const double rho = std::sqrt(q.x() * q.x() + q.y() * q.y()), z = q.z(), h = 0.5 * size.z();
      const double r0 = size.x(), r1 = kind == PrimitiveKind::kCone ? size.y() : size.x();
      return std::sqrt(std::min({segment_distance2(rho, z, 0, -h, r0, -h),
                                 segment_distance2(rho, z, r0, -h, r1, h),
                                 segment_distance2(rho, z, r1, h, 0, h)}));
    }
  }
  return kInf;
}

FittedPrimitive fit_sphere(std::span<const SurfaceSample> s) {
  if (s.size() < 4) return failed(PrimitiveKind::kSphere);
  const Vec3 m = centroid(s);
  double rms = 0;
  (void)point_axes(s, m, &rms);
  // |d|² + D·d + G = 0 with d = p - m (centred for conditioning).
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (const auto& x : s) {
    const Vec3 d = x.point - m;
    const Eigen::Vector4d row(d.x(), d.y(), d.z(), 1.0);
    A += row * row.transpose();
    b -= row * d.squaredNorm();
  }
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(A);
  const Eigen::Vector4d x = ldlt.solve(b);
  if (ldlt.info() != Eigen::Success || !x.allFinite()) return failed(PrimitiveKind::kSphere);
  const Vec3 c = -0.5 * x.head<3>();
  const double r2 = c.squaredNorm() - x[3];
  if (!(r2 > 0)) return failed(PrimitiveKind::kSphere);
  Vec3 mean_dir = Vec3::Zero();
  for (const auto& x : s) {
    const Vec3 d = x.point - m - c;
    if (d.norm() > 0) mean_dir += d.normalized();
  }
  if (mean_dir.norm() > kMaxOneSided * static_cast<double>(s.size()))
    return failed(PrimitiveKind::kSphere);
  FittedPrimitive p;
  p.kind = PrimitiveKind::kSphere;
  p.center = m + c;
  const double r = std::sqrt(r2);
  p.size = Vec3::Constant(r);
  score(p, s, rms);
  return p;
}

FittedPrimitive fit_cylinder(std::span<const SurfaceSample> s) {
  return best_round(s, false, false);
}

FittedPrimitive fit_cone(std::span<const SurfaceSample> s) { return best_round(s, true, false); }

FittedPrimitive fit_box(std::span<const SurfaceSample> s, std::span<const Eigen::Matrix3d> frames) {
  return box_in_frames(s, frames, true);
}

FittedPrimitive fit_best(std::span<const SurfaceSample> s, const PrimitiveFitSettings& settings,
                         std::span<const Eigen::Matrix3d> frames) {
  return best_fit(s, settings, frames, false);
}

Eigen::Matrix3d dominant_normal_frame(std::span<const SurfaceSample> s) {
  const double cos_tol = std::cos(5.0 * M_PI / 180.0), sin_tol = std::sin(5.0 * M_PI / 180.0);
  const Vec3 m = centroid(s);
  const Eigen::Matrix3d fallback = point_axes(s, m, nullptr);
  if (s.size() < 4) return fallback;
  // The direction (±) that most sample normals share, refined to their sign-aligned mean.
  auto dominant = [&](const std::vector<Vec3>& dirs) -> std::pair<Vec3, int> {
    const std::size_t stride = std::max<std::size_t>(1, dirs.size() / 64);
    int best_count = 0;
    Vec3 best = Vec3::Zero();
    for (std::size_t i = 0; i < dirs.size(); i += stride) {
      int count = 0;
      for (const auto& d : dirs) count += std::abs(d.dot(dirs[i])) > cos_tol;
      if (count > best_count) best_count = count, best = dirs[i];
    }
    Vec3 sum = Vec3::Zero();
    for (const auto& d : dirs)
      if (std::abs(d.dot(best)) > cos_tol) sum += d.dot(best) > 0 ? d : Vec3(-d);
    return {sum.norm() > 0 ? Vec3(sum.normalized()) : best, best_count};
  };
  std::vector<Vec3> dirs;
  dirs.reserve(s.size());
  for (const auto& x : s)
    if (x.normal.norm() > 0.5) dirs.push_back(x.normal.normalized());
  if (dirs.size() < 4) return fallback;
  const auto [a1, c1] = dominant(dirs);
  // A "dominant" direction carried by a handful of samples is no face (a sphere).
  if (c1 < static_cast<int>(std::max<std::size_t>(4, dirs.size() / 50))) return fallback;
  std::vector<Vec3> perp;
  for (const auto& d : dirs) {
    if (std::abs(d.dot(a1)) < sin_tol) perp.push_back((d - d.dot(a1) * a1).normalized());
  }
  if (perp.size() < 4) return fallback;
  const Vec3 a2 = dominant(perp).first;
  Eigen::Matrix3d f;
  f.col(0) = a1;
  f.col(1) = a2;
  return right_handed(f);
}

namespace {

void check_decomposition_settings(const PrimitiveFitSettings& st) {
  if (st.samples < 16) throw InputError("primitive fit: samples must be at least 16");
  if (st.max_primitives < 1) throw InputError("primitive fit: max_primitives must be at least 1");
  if (st.max_depth < 0) throw InputError("primitive fit: max_depth must be >= 0");
  if (st.split_planes < 1) throw InputError("primitive fit: split_planes must be at least 1");
  if (!(st.max_error >= 0) || !(st.min_part_size >= 0) || !(st.split_gain > 0) ||
      !(st.min_split_fraction >= 0 && st.min_split_fraction < 0.5) || !(st.cone_gain > 0)) {
    throw InputError(
        "primitive fit: max_error and min_part_size must be >= 0, split_gain and cone_gain > 0, "
        "min_split_fraction in [0, 0.5)");
  }
}

// One part of the decomposition: its samples, its best primitive, its split depth, and
// whether it is final (no split helps).
struct Part {
  std::vector<SurfaceSample> s;
  FittedPrimitive fit;
  int depth = 0;
  bool final = false;
};

constexpr std::size_t kMinPartSamples = 16;

// The split of one part by the best plane: the planes across the axes of its box (and its
// longest point axis when that differs by more than 10°) at split_planes even cuts, the best
// cut refined by halving steps; the children scored by their quick fits.
struct PlaneSplitter {
  const PrimitiveFitSettings& st;
  std::span<const Eigen::Matrix3d> frames;
  const Deadline& deadline;

  PlaneSplitter(const PrimitiveFitSettings& settings, std::span<const Eigen::Matrix3d> f,
                const Deadline& d)
      : st(settings), frames(f), deadline(d) {}

  const Part* p = nullptr;
  std::size_t n = 0, min_child = 0;
  std::vector<Vec3> axes;
  std::vector<SurfaceSample> lo, hi;
  std::vector<double> t;  // per sample: its coordinate along the axis being cut
  double best_score = kInf, best_t = 0;
  int best_axis = -1;

  // The best split of part `part` into lo_part and hi_part, or false.
  bool split(const Part& part, Part& lo_part, Part& hi_part) {
    p = &part;
    n = part.s.size();
    min_child =
        std::max(kMinPartSamples, static_cast<std::size_t>(std::ceil(st.min_split_fraction * n)));
    if (n < 2 * min_child) return false;
    set_axes();
    lo.reserve(n);
    hi.reserve(n);
    t.resize(n);
    if (!search_even_cuts()) return false;
    if (best_axis < 0) return false;
    refine_best_cut();
    if (!(best_score < st.split_gain * part.fit.mean_distance)) return false;
    lo_part.s.clear();
    hi_part.s.clear();
    for (std::size_t i = 0; i < n; ++i) {
      (part.s[i].point.dot(axes[static_cast<std::size_t>(best_axis)]) < best_t ? lo_part.s
                                                                              : hi_part.s)
          .push_back(part.s[i]);
    }
    lo_part.depth = hi_part.depth = part.depth + 1;
    lo_part.fit = best_fit(lo_part.s, st, frames, false);
    hi_part.fit = best_fit(hi_part.s, st, frames, false);
    return true;
  }

  void set_axes() {
    const FittedPrimitive box =
        p->fit.kind == PrimitiveKind::kBox ? p->fit : box_in_frames(p->s, frames, false);
    axes = {box.axes.col(0), box.axes.col(1), box.axes.col(2)};
    const Vec3 m = centroid(p->s);
    const Vec3 longest = point_axes(p->s, m, nullptr).col(0);
    bool dup = false;
    for (const auto& a : axes) dup |= std::abs(a.dot(longest)) > std::cos(10.0 * M_PI / 180.0);
    if (!dup) axes.push_back(longest);
  }

  std::vector<double> tmins, tmaxs;  // per axis: the samples' range along it

  // split_planes even cuts across each axis; false when the deadline ends the search.
  bool search_even_cuts() {
    tmins.resize(axes.size());
    tmaxs.resize(axes.size());
    for (std::size_t ax = 0; ax < axes.size(); ++ax) {
      if (deadline.expired()) return false;
      double tmin = kInf, tmax = -kInf;
      for (std::size_t i = 0; i < n; ++i) {
        t[i] = p->s[i].point.dot(axes[ax]);
        tmin = std::min(tmin, t[i]);
        tmax = std::max(tmax, t[i]);
      }
      tmins[ax] = tmin;
      tmaxs[ax] = tmax;
      for (int k = 1; k <= st.split_planes; ++k) {
        evaluate(static_cast<int>(ax), tmin + (tmax - tmin) * k / (st.split_planes + 1.0));
      }
    }
    return true;
  }

  // Three halving steps about the best cut.
  void refine_best_cut() {
    const std::size_t ax = static_cast<std::size_t>(best_axis);
    for (std::size_t i = 0; i < n; ++i) t[i] = p->s[i].point.dot(axes[ax]);
    double step = (tmaxs[ax] - tmins[ax]) / (st.split_planes + 1.0);
    for (int r = 0; r < 3 && !deadline.expired(); ++r) {
      step *= 0.5;
      const double centre = best_t;
      evaluate(best_axis, centre - step);
      evaluate(best_axis, centre + step);
    }
  }

  // The cut at `cut` along axis `ax` (t holds the coordinates along it): scored when both
  // children are big enough and neither is a peel.
  void evaluate(int ax, double cut) {
    lo.clear();
    hi.clear();
    Aabb lo_box, hi_box;
    double lo_n = 0, hi_n = 0;  // Σ n·axis per child
    for (std::size_t i = 0; i < n; ++i) {
      const double na = p->s[i].normal.dot(axes[static_cast<std::size_t>(ax)]);
      if (t[i] < cut) {
        lo.push_back(p->s[i]);
        lo_box.extend(p->s[i].point);
        lo_n += na;
      } else {
        hi.push_back(p->s[i]);
        hi_box.extend(p->s[i].point);
        hi_n += na;
      }
    }
    if (lo.size() < min_child || hi.size() < min_child) return;
    if (lo_box.extent().maxCoeff() < st.min_part_size ||
        hi_box.extent().maxCoeff() < st.min_part_size)
      return;
    // A child whose normals mostly point one way along the cut axis is a peel (one face of
    // the part sliced off with its skin), not a part.
    if (std::abs(lo_n) > kMaxPeel * static_cast<double>(lo.size()) ||
        std::abs(hi_n) > kMaxPeel * static_cast<double>(hi.size()))
      return;
    const FittedPrimitive a = best_fit(lo, st, frames, true);
    const FittedPrimitive b = best_fit(hi, st, frames, true);
    const double sc = (a.mean_distance * static_cast<double>(lo.size()) +
                       b.mean_distance * static_cast<double>(hi.size())) /
                      static_cast<double>(n);
    if (sc < best_score) best_score = sc, best_t = cut, best_axis = ax;
  }
};

// The open part with the largest total misfit (-1: none is left to split).
int worst_open_part(const std::vector<Part>& parts, const PrimitiveFitSettings& st) {
  int pick = -1;
  double worst = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const Part& p = parts[i];
    if (p.final || p.depth >= st.max_depth || !(p.fit.fit_error > st.max_error)) continue;
    const double misfit = p.fit.mean_distance * static_cast<double>(p.s.size());
    if (pick < 0 || misfit > worst) pick = static_cast<int>(i), worst = misfit;
  }
  return pick;
}

}  // namespace

PrimitiveDecomposition decompose_into_primitives(const TriangleMesh& mesh,
                                                 const PrimitiveFitSettings& st, std::uint64_t seed,
                                                 const Deadline& deadline) {
  check_decomposition_settings(st);
  if (!(mesh.total_area() > 0)) {
    throw InputError("primitive fit: the mesh has no surface area (no non-degenerate triangle)");
  }
  if (!(mesh.bounds().diagonal() > 0)) {
    throw InputError("primitive fit: every vertex of the mesh is in one point");
  }
  PrimitiveDecomposition out;
  const auto all = sample_surface(mesh, static_cast<std::size_t>(st.samples), seed);
  out.samples = static_cast<int>(all.size());
  const double area_per_sample = mesh.total_area() / static_cast<double>(all.size());
  const Eigen::Matrix3d global = dominant_normal_frame(all);
  const std::span<const Eigen::Matrix3d> frames(&global, 1);

  std::vector<Part> parts;
  parts.push_back({all, best_fit(all, st, frames, false), 0, false});
  out.whole = parts.front().fit;
  out.whole.area = mesh.total_area();
  while (static_cast<int>(parts.size()) < st.max_primitives) {
    const int pick = worst_open_part(parts, st);
    if (pick < 0) break;
    if (deadline.expired()) {
      out.complete = false;
      break;
    }
    Part lo, hi;
    PlaneSplitter splitter(st, frames, deadline);
    if (!splitter.split(parts[static_cast<std::size_t>(pick)], lo, hi)) {
      parts[static_cast<std::size_t>(pick)].final = true;
      if (deadline.expired()) {
        out.complete = false;
        break;
      }
      continue;
    }
    ++out.splits;
    parts[static_cast<std::size_t>(pick)] = std::move(lo);
    parts.push_back(std::move(hi));
  }
  fill_cover(out.whole, all, area_per_sample);
  for (auto& p : parts) {
    p.fit.area = area_per_sample * static_cast<double>(p.s.size());
    p.fit.depth = p.depth;
    fill_cover(p.fit, p.s, area_per_sample);
    out.primitives.push_back(p.fit);
  }
  std::stable_sort(
      out.primitives.begin(), out.primitives.end(),
      [](const FittedPrimitive& a, const FittedPrimitive& b) { return a.area > b.area; });
  return out;
}

}  // namespace pickplan::geometry
