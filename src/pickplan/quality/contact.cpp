#include "pickplan/quality/contact.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <string>

#include "pickplan/core/error.hpp"

namespace pickplan::quality {

void build_wrench_generators(std::span<const Contact> contacts, const WrenchSpaceSettings& s,
                             std::vector<Wrench>& out, std::vector<std::uint32_t>& offsets) {
  if (s.cone_edges < 3 || s.cone_edges > 1024) {
    throw InputError("wrench space: cone_edges must be in [3, 1024]");
  }
  if (!(s.torque_radius > 0) || !std::isfinite(s.torque_radius)) {
    throw InputError("wrench space: torque_radius must be positive (the object's max radius)");
  }
  if (!s.torque_center.allFinite()) throw InputError("wrench space: torque_center is not finite");
  out.clear();
  offsets.clear();
  const double inv_rho = 1.0 / s.torque_radius;
  const int m = s.cone_edges;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const Contact& c = contacts[i];
    const double len = c.normal.norm();
    if (!c.point.allFinite() || !c.normal.allFinite() || !(len > 1e-12)) {
      throw InputError("contact " + std::to_string(i) + ": point and normal must be finite, " +
                       "normal non-zero");
    }
    if (!(c.friction >= 0) || !std::isfinite(c.friction)) {
      throw InputError("contact " + std::to_string(i) + ": friction must be finite and >= 0");
    }
    if (!(c.torsional_friction >= 0) || !std::isfinite(c.torsional_friction)) {
      throw InputError("contact " + std::to_string(i) + ": torsional friction must be >= 0");
    }
    offsets.push_back(static_cast<std::uint32_t>(out.size()));
    const Vec3 n = c.normal / len;
    const Vec3 r = c.point - s.torque_center;
    // Tangent basis (see Contact::tangent).
    if (!c.tangent.allFinite())
      throw InputError("contact " + std::to_string(i) + ": tangent is not finite");
    Vec3 t1 = c.tangent - c.tangent.dot(n) * n;
    if (t1.norm() <= 1e-9 * std::max(1.0, c.tangent.norm())) t1 = n.cross(r);
    if (t1.norm() <= 1e-9 * std::max(r.norm(), 1e-300)) {
      int k = 0;
      if (std::abs(n.y()) < std::abs(n[k])) k = 1;
      if (std::abs(n.z()) < std::abs(n[k])) k = 2;
      t1 = n.cross(Vec3::Unit(k));
    }
    t1.normalize();
    const Vec3 t2 = n.cross(t1);
    auto push = [&](const Vec3& f, double torsion) {
      Wrench w;
      w.head<3>() = f;
      w.tail<3>() = (r.cross(f) + torsion * n) * inv_rho;
      out.push_back(w);
    };
    if (c.friction == 0) {
      push(n, 0);
    } else {
      for (int j = 0; j < m; ++j) {
        const double th = 2.0 * std::numbers::pi * j / m;
        push(n + c.friction * (std::cos(th) * t1 + std::sin(th) * t2), 0);
      }
    }
    if (c.model == ContactModel::kSoftFinger && c.torsional_friction > 0) {
      push(n, c.torsional_friction);
      push(n, -c.torsional_friction);
    }
  }
  offsets.push_back(static_cast<std::uint32_t>(out.size()));
}

}  // namespace pickplan::quality
