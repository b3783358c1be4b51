#include "pickplan/collision/sphere_cache.hpp"

#include <cmath>
#include <string_view>
#include <vector>

#include "pickplan/core/cache.hpp"
#include "pickplan/geometry/mesh_hash.hpp"

namespace pickplan::collision {
namespace {

constexpr std::string_view kMagic("PPSPHM01", 8);
constexpr std::uint64_t kFormat = 1;  // bump when the file layout or generation changes

struct Hasher : cache::Hasher {
  void pose(const Pose& p) { bytes(p.matrix().data(), sizeof(double) * 16); }
  void vec(const Vec3& v) { bytes(v.data(), sizeof(double) * 3); }
};

void hash_shape(Hasher& h, const Shape& s) {
  h.pod(static_cast<int>(s.kind));
  h.pose(s.pose);
  h.vec(s.size);
  h.pod(s.radius);
  h.pod(s.length);
  if (s.mesh) geometry::hash_mesh(h, *s.mesh);
}

void write_spheres(cache::Writer& w, const std::vector<std::vector<Sphere>>& lists) {
  w.pod(static_cast<std::uint64_t>(lists.size()));
  for (const auto& l : lists) {
    w.pod(static_cast<std::uint64_t>(l.size()));
    for (const auto& s : l) {
      w.pod(s.center.x()), w.pod(s.center.y()), w.pod(s.center.z());
      w.pod(s.radius);
    }
  }
}

void read_spheres(cache::Reader& r, std::vector<std::vector<Sphere>>& lists) {
  lists.resize(r.count(8));
  for (auto& l : lists) {
    l.resize(r.count(32));
    for (auto& s : l) {
      double x = 0, y = 0, z = 0;
      r.pod(x), r.pod(y), r.pod(z), r.pod(s.radius);
      s.center = Vec3(x, y, z);
    }
  }
}

}  // namespace

std::string sphere_model_key(const robot::RobotModel& model, const RobotBodies& links,
                             const SphereCoverSettings& cover, const PairTableSettings& tables) {
  Hasher h;
  h.pod(kFormat);
  h.pod(model.links.size());
  for (const auto& j : model.joints) {
    h.pod(static_cast<int>(j.type));
    h.pod(j.parent_link), h.pod(j.child_link), h.pod(j.q_index);
    h.pose(j.origin);
    h.vec(j.axis);
    h.pod(j.has_position_limits), h.pod(j.lower), h.pod(j.upper);
    h.pod(j.mimic.has_value());
    if (j.mimic) h.pod(j.mimic->joint), h.pod(j.mimic->multiplier), h.pod(j.mimic->offset);
  }
  h.pod(links.bodies.size());
  for (const auto& b : links.bodies) {
    h.pod(b.link), h.pod(b.attached);
    h.pod(b.shapes.size());
    for (const auto& s : b.shapes) hash_shape(h, s);
  }
  h.bytes(links.self_pairs.data(), links.self_pairs.size() * sizeof(links.self_pairs[0]));
  h.pod(cover.max_radius), h.pod(cover.max_edge), h.pod(cover.max_overshoot);
  h.pod(cover.piece_edge), h.pod(cover.coarse_overshoot);
  h.pod(tables.max_joints), h.pod(tables.bits_2d), h.pod(tables.bits_3d);
  h.pod(tables.max_evaluations), h.pod(tables.stop_levels), h.pod(tables.exact_max_joints);
  return h.hex();
}

std::filesystem::path sphere_cache_dir() { return cache::cache_dir(); }

namespace {
constexpr std::string_view kCoverMagic("PPCOVER2", 8);
}

std::filesystem::path mesh_cover_path(const geometry::TriangleMesh& mesh,
                                      const SphereCoverSettings& cover) {
  const auto dir = cache::cache_dir();
  if (dir.empty()) return {};
  Hasher h;
  h.bytes(kCoverMagic.data(), kCoverMagic.size());
  geometry::hash_mesh(h, mesh);
  h.pod(cover.max_overshoot), h.pod(cover.piece_edge);
  return dir / "covers" / (h.hex() + ".bin");
}

bool save_mesh_cover(const std::vector<Sphere>& spheres, const std::filesystem::path& path) {
  cache::Writer w;
  write_spheres(w, {spheres});
  return cache::write_file(path, kCoverMagic, w.out);
}

std::optional<std::vector<Sphere>> read_mesh_cover(const std::filesystem::path& path) {
  const auto bytes = cache::read_file(path, kCoverMagic);
  if (!bytes) return std::nullopt;
  cache::Reader r{*bytes};
  std::vector<std::vector<Sphere>> lists;
  read_spheres(r, lists);
  if (!r.done() || lists.size() != 1 || lists[0].empty()) return std::nullopt;
  for (const auto& s : lists[0]) {
    if (!s.center.allFinite() || !std::isfinite(s.radius) || !(s.radius > 0)) return std::nullopt;
  }
  return std::move(lists[0]);
}

bool save_sphere_model(const SphereModel& m, const std::filesystem::path& path) {
  cache::Writer w;
  w.pod(kFormat);
  write_spheres(w, m.link_spheres);
  write_spheres(w, m.link_coarse);
  w.pod(static_cast<std::uint64_t>(m.pair_tables.size()));
  for (const auto& t : m.pair_tables) {
    w.pod(t.link_a), w.pod(t.link_b);
    w.vec(t.q), w.vec(t.lo), w.vec(t.hi);
    w.pod(t.bits);
    w.vec(t.free);
    w.pod(static_cast<std::uint8_t>(t.exact));
    w.pod(t.certified);
    w.pod(static_cast<std::uint64_t>(t.evaluations));
  }
  return cache::write_file(path, kMagic, w.out);
}

std::optional<SphereModel> read_sphere_model(const std::filesystem::path& path,
                                             std::size_t links) {
  const auto bytes = cache::read_file(path, kMagic);
  if (!bytes) return std::nullopt;
  cache::Reader r{*bytes};
  std::uint64_t format = 0;
  r.pod(format);
  if (!r.ok || format != kFormat) return std::nullopt;
  SphereModel m;
  read_spheres(r, m.link_spheres);
  read_spheres(r, m.link_coarse);
  m.pair_tables.resize(r.count(64));
  for (auto& t : m.pair_tables) {
    r.pod(t.link_a), r.pod(t.link_b);
    r.vec(t.q), r.vec(t.lo), r.vec(t.hi);
    r.pod(t.bits);
    r.vec(t.free);
    std::uint8_t exact = 0;
    r.pod(exact);
    t.exact = exact != 0;
    r.pod(t.certified);
    std::uint64_t ev = 0;
    r.pod(ev);
    t.evaluations = ev;
    const auto L = static_cast<int>(links);
    if (t.link_a < 0 || t.link_a >= L || t.link_b < 0 || t.link_b >= L || t.q.empty() ||
        t.q.size() > 3 || t.lo.size() != t.q.size() || t.hi.size() != t.q.size() || t.bits < 0 ||
        t.bits > 16 ||
        t.free.size() != ((std::size_t{1} << (t.bits * t.q.size())) + 63) / 64)
      r.ok = false;
  }
  if (!r.done() || m.link_spheres.size() != links ||
      (!m.link_coarse.empty() && m.link_coarse.size() != links))
    return std::nullopt;
  return m;
}

}  // namespace pickplan::collision
