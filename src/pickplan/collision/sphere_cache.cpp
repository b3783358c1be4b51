#include "pickplan/collision/sphere_cache.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <vector>

namespace pickplan::collision {
namespace {

constexpr char kMagic[8] = {'P', 'P', 'S', 'P', 'H', 'M', '0', '1'};
constexpr std::uint64_t kFormat = 1;  // bump when the file layout or generation changes

/// FNV-1a, 64 bits: a cache key, not a security boundary (a collision only costs a wrong
/// cache hit between two robots whose every input hashes alike).
struct Hasher {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof(v));
  }
  void pose(const Pose& p) { bytes(p.matrix().data(), sizeof(double) * 16); }
  void vec(const Vec3& v) { bytes(v.data(), sizeof(double) * 3); }
};

void hash_shape(Hasher& h, const Shape& s) {
  h.pod(static_cast<int>(s.kind));
  h.pose(s.pose);
  h.vec(s.size);
  h.pod(s.radius);
  h.pod(s.length);
  if (s.mesh) {
    h.pod(s.mesh->vertices().size());
    for (const auto& v : s.mesh->vertices()) h.vec(v);
    h.pod(s.mesh->triangles().size());
    h.bytes(s.mesh->triangles().data(), s.mesh->triangles().size() * sizeof(s.mesh->triangles()[0]));
  }
}

struct Writer {
  std::ofstream& os;
  template <class T>
  void pod(const T& v) {
    os.write(reinterpret_cast<const char*>(&v), sizeof(v));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) os.write(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
  }
  void spheres(const std::vector<std::vector<Sphere>>& lists) {
    pod(static_cast<std::uint64_t>(lists.size()));
    for (const auto& l : lists) {
      pod(static_cast<std::uint64_t>(l.size()));
      for (const auto& s : l) {
        pod(s.center.x()), pod(s.center.y()), pod(s.center.z());
        pod(s.radius);
      }
    }
  }
};

struct Reader {
  std::ifstream& is;
  std::uint64_t left;  // bytes the file still holds: bounds every count read
  bool ok = true;
  template <class T>
  void pod(T& v) {
    if (!ok || left < sizeof(T)) {
      ok = false;
      return;
    }
    is.read(reinterpret_cast<char*>(&v), sizeof(T));
    left -= sizeof(T);
    ok = static_cast<bool>(is);
  }
  std::uint64_t count(std::size_t item) {
    std::uint64_t n = 0;
    pod(n);
    if (ok && n > left / std::max<std::size_t>(1, item)) ok = false;
    return ok ? n : 0;
  }
  template <class T>
  void vec(std::vector<T>& v) {
    const std::uint64_t n = count(sizeof(T));
    if (!ok) return;
    v.resize(n);
    if (n) is.read(reinterpret_cast<char*>(v.data()), sizeof(T) * n);
    left -= sizeof(T) * n;
    ok = static_cast<bool>(is);
  }
  void spheres(std::vector<std::vector<Sphere>>& lists) {
    lists.resize(count(8));
    for (auto& l : lists) {
      l.resize(count(32));
      for (auto& s : l) {
        double x = 0, y = 0, z = 0;
        pod(x), pod(y), pod(z), pod(s.radius);
        s.center = Vec3(x, y, z);
      }
    }
  }
};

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
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h.h));
  return buf;
}

std::filesystem::path sphere_cache_dir() {
  if (const char* d = std::getenv("PICKPLAN_CACHE_DIR"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d)
    return std::filesystem::path(d) / "pickplan";
  if (const char* d = std::getenv("HOME"); d && *d)
    return std::filesystem::path(d) / ".cache" / "pickplan";
  return {};
}

bool save_sphere_model(const SphereModel& m, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  const auto tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) return false;
    Writer w{os};
    os.write(kMagic, sizeof(kMagic));
    w.pod(kFormat);
    w.spheres(m.link_spheres);
    w.spheres(m.link_coarse);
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
    if (!os.flush()) {
      std::filesystem::remove(tmp, ec);
      return false;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) std::filesystem::remove(tmp, ec);
  return !ec;
}

std::optional<SphereModel> read_sphere_model(const std::filesystem::path& path,
                                             std::size_t links) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > (std::uintmax_t{1} << 30)) return std::nullopt;
  std::ifstream is(path, std::ios::binary);
  char magic[sizeof(kMagic)];
  if (!is.read(magic, sizeof(magic)) || std::memcmp(magic, kMagic, sizeof(magic)) != 0)
    return std::nullopt;
  Reader r{is, size - sizeof(kMagic)};
  std::uint64_t format = 0;
  r.pod(format);
  if (!r.ok || format != kFormat) return std::nullopt;
  SphereModel m;
  r.spheres(m.link_spheres);
  r.spheres(m.link_coarse);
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
  if (!r.ok || r.left != 0 || m.link_spheres.size() != links ||
      (!m.link_coarse.empty() && m.link_coarse.size() != links))
    return std::nullopt;
  return m;
}

}  // namespace pickplan::collision
