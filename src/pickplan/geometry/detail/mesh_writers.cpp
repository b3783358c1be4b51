// Plain writers for the formats `pickplan mesh repair` emits.
#include <cstring>
#include <ostream>

#include "pickplan/geometry/detail/readers.hpp"

namespace pickplan::geometry::detail {
namespace {

void put_f32(std::ostream& out, double x) {
  const auto f = static_cast<float>(x);
  char b[4];
  std::memcpy(b, &f, 4);
  out.write(b, 4);
}
void put_u32(std::ostream& out, std::uint32_t x) {
  const char b[4] = {static_cast<char>(x & 0xff), static_cast<char>((x >> 8) & 0xff),
                     static_cast<char>((x >> 16) & 0xff), static_cast<char>((x >> 24) & 0xff)};
  out.write(b, 4);
}

}  // namespace

void write_stl(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out) {
  char header[80] = {};
  std::strncpy(header, "binary STL written by pickplan", sizeof(header) - 1);
  out.write(header, 80);
  put_u32(out, static_cast<std::uint32_t>(t.size()));
  for (const auto& f : t) {
    Vec3 n = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]);
    const double len = n.norm();
    n = len > 0 ? Vec3(n / len) : Vec3::Zero();
    for (int i = 0; i < 3; ++i) put_f32(out, n[i]);
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) put_f32(out, v[f[k]][i]);
    }
    out.write("\0\0", 2);
  }
}

void write_obj(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out) {
  out << "# written by pickplan\n";
  out.precision(17);
  for (const auto& p : v) out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const auto& f : t) out << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
}

void write_ply(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out) {
  out << "ply\nformat binary_little_endian 1.0\ncomment written by pickplan\n"
      << "element vertex " << v.size() << "\nproperty double x\nproperty double y\n"
      << "property double z\nelement face " << t.size()
      << "\nproperty list uchar uint vertex_indices\nend_header\n";
  for (const auto& p : v) {
    for (int i = 0; i < 3; ++i) {
      char b[8];
      std::memcpy(b, &p[i], 8);
      out.write(b, 8);
    }
  }
  for (const auto& f : t) {
    out.put(3);
    for (int k = 0; k < 3; ++k) put_u32(out, f[k]);
  }
}

void write_off(const std::vector<Vec3>& v, const std::vector<Tri>& t, std::ostream& out) {
  out << "OFF\n" << v.size() << ' ' << t.size() << " 0\n";
  out.precision(17);
  for (const auto& p : v) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const auto& f : t) out << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
}

}  // namespace pickplan::geometry::detail
