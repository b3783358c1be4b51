#include "pickplan/geometry/raycaster.hpp"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"

namespace pickplan::geometry {
namespace {

// Coordinates beyond this do not survive the conversion to Embree's float.
constexpr double kFloatSafe = 1e30;

// One Embree primitive: the plane of its mesh triangle in double precision, 32 bytes so that a
// hit costs one cache line (the whole array stays small enough for L2 on mid-size meshes).
struct alignas(32) Prim {
  Vec3 normal;    // the mesh face normal (unit)
  double offset;  // normal · corner 0
};

void check_ray(const Ray& r, const char* where) {
  const double len2 = r.dir.squaredNorm();
  const bool ok = r.origin.allFinite() && r.dir.allFinite() && len2 > 0 && std::isfinite(len2) &&
                  r.origin.cwiseAbs().maxCoeff() < kFloatSafe && r.tmin >= 0 && !std::isnan(r.tmax);
  if (!ok) {
    throw InputError(std::string("RayCaster::") + where +
                     ": invalid ray (origin and dir must be finite, |origin| < 1e30, dir "
                     "non-zero with |dir|^2 finite, tmin >= 0, tmax not NaN); check how the "
                     "ray was built");
  }
}

// Double-precision distance to the plane of the triangle Embree reported. Embree's float t is
// only kept when the ray grazes the plane (|cos| < 1e-9), where the plane distance is no better.
// The barycentrics are Embree's (float precision); the point is origin + t·dir.
inline void refine(const Prim& p, std::uint32_t triangle, const Ray& ray, double dir_len, float tf,
                   float uf, float vf, RayHit& out) {
  const double nd = p.normal.dot(ray.dir);
  double t = static_cast<double>(tf) / dir_len;
  if (std::abs(nd) > 1e-9 * dir_len) {
    const double td = (p.offset - p.normal.dot(ray.origin)) / nd;
    if (std::isfinite(td)) t = td;
  }
  // Embree found the hit inside [tmin, tmax]; rounding must not move it out.
  t = std::clamp(t, ray.tmin, ray.tmax);
  out.hit = true;
  out.t = t;
  out.triangle = triangle;
  out.point = ray.origin + t * ray.dir;
  out.normal = p.normal;
  out.u = uf;
  out.v = vf;
}

inline void set_miss(RayHit& h) { h = RayHit{}; }

// Hits collected by count_crossings: the context is passed to Embree's filter callback.
constexpr int kMaxDistinctHits = 256;
struct CountContext {
  RTCIntersectContext base;  // must stay first: Embree hands back a pointer to it
  const std::vector<Prim>* prims;
  const Ray* ray;
  double dir_len;
  double tol;  // hits closer than this in t are the same crossing
  int count;
  int stored;
  double ts[kMaxDistinctHits];
  std::uint32_t ids[kMaxDistinctHits];
};

void count_filter(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<CountContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    args->valid[i] = 0;  // reject: keep traversing for every hit
    const std::uint32_t id = RTCHitN_primID(args->hit, args->N, i);
    RayHit h;
    refine((*ctx->prims)[id], 0, *ctx->ray, ctx->dir_len, RTCRayN_tfar(args->ray, args->N, i),
           RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i), h);
    bool duplicate = false;
    for (int k = 0; k < ctx->stored && !duplicate; ++k) {
      duplicate = ctx->ids[k] == id || std::abs(ctx->ts[k] - h.t) <= ctx->tol;
    }
    if (duplicate) continue;
    if (ctx->stored < kMaxDistinctHits) {
      ctx->ts[ctx->stored] = h.t;
      ctx->ids[ctx->stored] = id;
      ++ctx->stored;
    }
    ++ctx->count;
  }
}

inline void fill_rtc_ray(const Ray& r, double len, float& ox, float& oy, float& oz, float& dx,
                         float& dy, float& dz, float& tnear, float& tfar) {
  const double inv = 1.0 / len;
  ox = static_cast<float>(r.origin.x());
  oy = static_cast<float>(r.origin.y());
  oz = static_cast<float>(r.origin.z());
  dx = static_cast<float>(r.dir.x() * inv);
  dy = static_cast<float>(r.dir.y() * inv);
  dz = static_cast<float>(r.dir.z() * inv);
  tnear = static_cast<float>(r.tmin * len);
  tfar = static_cast<float>(r.tmax * len);  // inf stays inf; overflow becomes inf
}

}  // namespace

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Prim> prims;                   // index = Embree primID
  std::vector<std::uint32_t> prim_triangle;  // Embree primID -> mesh triangle
  std::size_t num_triangles = 0;
  double build_seconds = 0;
  double scale = 1;  // mesh size, for the crossing merge tolerance
  int packet_width = 8;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  [[noreturn]] void fail(const char* step) const {
    const RTCError e = device != nullptr ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
    throw Error(std::string("RayCaster: Embree failed to ") + step + " (RTCError " +
                std::to_string(static_cast<int>(e)) +
                "); check that the CPU supports SSE2 and that memory is available");
  }

  template <int N, typename Packet>
  void trace_packets(std::span<const Ray> rays, std::span<RayHit> hits) const;
};

RayCaster::RayCaster(const TriangleMesh& mesh, const Deadline& deadline)
    : impl_(std::make_unique<Impl>()) {
  const Stopwatch watch;
  Impl& m = *impl_;
  m.num_triangles = mesh.num_triangles();
  m.scale = std::max(mesh.bounds().diagonal(), 1e-300);
  if (!mesh.bounds().empty()) m.scale += mesh.bounds().center().norm();

  m.device = rtcNewDevice("threads=1,set_affinity=0,verbose=0");
  if (m.device == nullptr) m.fail("create a device");
  m.packet_width =
      rtcGetDeviceProperty(m.device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) ? 16 : 8;
  m.scene = rtcNewScene(m.device);
  if (m.scene == nullptr) m.fail("create a scene");
  rtcSetSceneFlags(m.scene, static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_ROBUST |
                                                       RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);

  // Keep the triangles Embree can represent: finite, non-degenerate, within float range.
  const auto& verts = mesh.vertices();
  auto usable = [&](const Vec3& p) {
    return p.allFinite() && p.cwiseAbs().maxCoeff() < kFloatSafe;
  };
  std::vector<std::uint32_t> index;
  index.reserve(3 * mesh.num_triangles());
  m.prims.reserve(mesh.num_triangles());
  for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
    const Tri& t = mesh.triangle(f);
    const Vec3& a = verts[t[0]];
    const Vec3& b = verts[t[1]];
    const Vec3& c = verts[t[2]];
    if (!usable(a) || !usable(b) || !usable(c) || !(mesh.face_area(f) > 0)) continue;
    Prim p;
    p.normal = mesh.face_normal(f);
    p.offset = p.normal.dot(a);
    m.prims.push_back(p);
    m.prim_triangle.push_back(static_cast<std::uint32_t>(f));
    index.insert(index.end(), t.begin(), t.end());
  }

  if (!m.prims.empty()) {
    RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (geom == nullptr) m.fail("create the triangle geometry");
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
    // One spare vertex: Embree may read 16 bytes at the last float3.
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), verts.size() + 1));
    auto* ib = static_cast<std::uint32_t*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(std::uint32_t), m.prims.size()));
    if (vb == nullptr || ib == nullptr) {
      rtcReleaseGeometry(geom);
      m.fail("allocate the geometry buffers");
    }
    for (std::size_t i = 0; i < verts.size(); ++i) {
      const Vec3& p = verts[i];
      const bool ok = usable(p);  // unusable vertices are referenced by no kept triangle
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = ok ? static_cast<float>(p[k]) : 0.0f;
    }
    for (int k = 0; k < 3; ++k) vb[3 * verts.size() + k] = 0.0f;
    std::copy(index.begin(), index.end(), ib);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(m.scene, geom);
    rtcReleaseGeometry(geom);
  }
  // The build reports its progress; answering false there cancels it.
  Deadline limit = deadline;
  if (limit.limited()) {
    rtcSetSceneProgressMonitorFunction(
        m.scene, [](void* d, double) { return !static_cast<const Deadline*>(d)->expired(); },
        &limit);
  }
  rtcCommitScene(m.scene);
  const RTCError built = rtcGetDeviceError(m.device);
  if (built == RTC_ERROR_CANCELLED || (built == RTC_ERROR_NONE && limit.limited() && limit.expired())) {
    throw BudgetExceeded("the budget ran out building the ray caster of the mesh (" +
                         std::to_string(mesh.num_triangles()) +
                         " triangles); give a larger budget");
  }
  if (built != RTC_ERROR_NONE) m.fail("build the scene");
  m.build_seconds = watch.seconds();
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

std::size_t RayCaster::num_triangles() const { return impl_->num_triangles; }
std::size_t RayCaster::num_skipped() const { return impl_->num_triangles - impl_->prims.size(); }
double RayCaster::build_seconds() const { return impl_->build_seconds; }
int RayCaster::packet_width() const { return impl_->packet_width; }

RayHit RayCaster::intersect(const Ray& ray) const {
  check_ray(ray, "intersect");
  RayHit out;
  if (!(ray.tmin <= ray.tmax) || impl_->prims.empty()) return out;
  const double len = ray.dir.norm();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  fill_rtc_ray(ray, len, rh.ray.org_x, rh.ray.org_y, rh.ray.org_z, rh.ray.dir_x, rh.ray.dir_y,
               rh.ray.dir_z, rh.ray.tnear, rh.ray.tfar);
  rh.ray.time = 0;
  rh.ray.mask = ~0u;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    refine(impl_->prims[rh.hit.primID], impl_->prim_triangle[rh.hit.primID], ray, len, rh.ray.tfar,
           rh.hit.u, rh.hit.v, out);
  }
  return out;
}

template <int N, typename Packet>
void RayCaster::Impl::trace_packets(std::span<const Ray> rays, std::span<RayHit> hits) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  alignas(64) int valid[N];
  alignas(64) double len[N];
  Packet pk;
  for (std::size_t base = 0; base < rays.size(); base += N) {
    const std::size_t n = std::min<std::size_t>(N, rays.size() - base);
    bool any = false;
    for (int i = 0; i < N; ++i) {
      valid[i] = 0;
      pk.ray.org_x[i] = pk.ray.org_y[i] = pk.ray.org_z[i] = 0;
      pk.ray.dir_x[i] = pk.ray.dir_y[i] = 0;
      pk.ray.dir_z[i] = 1;
      pk.ray.tnear[i] = 0;
      pk.ray.tfar[i] = -1;
      pk.ray.time[i] = 0;
      pk.ray.mask[i] = ~0u;
      pk.ray.id[i] = static_cast<unsigned>(i);
      pk.ray.flags[i] = 0;
      pk.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      pk.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      if (static_cast<std::size_t>(i) >= n) continue;
      const Ray& r = rays[base + i];
      set_miss(hits[base + i]);
      if (!(r.tmin <= r.tmax)) continue;
      len[i] = r.dir.norm();
      fill_rtc_ray(r, len[i], pk.ray.org_x[i], pk.ray.org_y[i], pk.ray.org_z[i], pk.ray.dir_x[i],
                   pk.ray.dir_y[i], pk.ray.dir_z[i], pk.ray.tnear[i], pk.ray.tfar[i]);
      valid[i] = -1;
      any = true;
    }
    if (!any) continue;
    if constexpr (N == 16) {
      rtcIntersect16(valid, scene, &ctx, &pk);
    } else {
      rtcIntersect8(valid, scene, &ctx, &pk);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (valid[i] == 0 || pk.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      const std::uint32_t id = pk.hit.primID[i];
      refine(prims[id], prim_triangle[id], rays[base + i], len[i], pk.ray.tfar[i], pk.hit.u[i],
             pk.hit.v[i], hits[base + i]);
    }
  }
}

void RayCaster::intersect(std::span<const Ray> rays, std::span<RayHit> hits) const {
  if (rays.size() != hits.size()) {
    throw InputError("RayCaster::intersect: " + std::to_string(rays.size()) + " rays but " +
                     std::to_string(hits.size()) +
                     " hit slots; pass a hits span of the same size as rays");
  }
  for (const Ray& r : rays) check_ray(r, "intersect(batch)");
  if (impl_->prims.empty()) {
    for (RayHit& h : hits) set_miss(h);
    return;
  }
  if (impl_->packet_width == 16) {
    impl_->trace_packets<16, RTCRayHit16>(rays, hits);
  } else {
    impl_->trace_packets<8, RTCRayHit8>(rays, hits);
  }
}

bool RayCaster::occluded(const Ray& ray) const {
  check_ray(ray, "occluded");
  if (!(ray.tmin <= ray.tmax) || impl_->prims.empty()) return false;
  const double len = ray.dir.norm();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  fill_rtc_ray(ray, len, r.org_x, r.org_y, r.org_z, r.dir_x, r.dir_y, r.dir_z, r.tnear, r.tfar);
  r.time = 0;
  r.mask = ~0u;
  r.id = 0;
  r.flags = 0;
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar == -std::numeric_limits<float>::infinity();
}

int RayCaster::count_crossings(const Ray& ray) const {
  check_ray(ray, "count_crossings");
  if (!(ray.tmin <= ray.tmax) || impl_->prims.empty()) return 0;
  const double len = ray.dir.norm();
  CountContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.base.filter = &count_filter;
  ctx.prims = &impl_->prims;
  ctx.ray = &ray;
  ctx.dir_len = len;
  ctx.tol = 1e-9 * (impl_->scale + ray.origin.norm()) / len;
  ctx.count = 0;
  ctx.stored = 0;
  RTCRayHit rh;
  fill_rtc_ray(ray, len, rh.ray.org_x, rh.ray.org_y, rh.ray.org_z, rh.ray.dir_x, rh.ray.dir_y,
               rh.ray.dir_z, rh.ray.tnear, rh.ray.tfar);
  rh.ray.time = 0;
  rh.ray.mask = ~0u;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx.base, &rh);
  return ctx.count;
}

}  // namespace pickplan::geometry
