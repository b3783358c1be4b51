// Articulated closing by conservative advancement (see closing.hpp).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/hand/detail/closing_impl.hpp"
#include "pickplan/hand/distance.hpp"

namespace pickplan::hand::detail {

Capsule world_capsule(const Pose& link_pose, const robot::Geometry& g) {
  const Pose T = link_pose * g.origin;
  const Vec3 half =
      T.linear().col(2) * (g.kind == robot::Geometry::Kind::kCapsule ? 0.5 * g.length : 0.0);
  return {T.translation() - half, T.translation() + half, g.radius};
}

namespace {

bool is_round(const robot::Geometry& g) {
  return g.kind == robot::Geometry::Kind::kCapsule || g.kind == robot::Geometry::Kind::kSphere;
}

struct ChainJoint {
  int joint = -1;
  int q = -1;        // driving independent joint, -1 for fixed joints
  double gain = 0;   // d(joint value)/d(q)
  double reach = 1;  // revolute: bound on the link's distance from this joint's axis; prismatic: 1
};

struct MovingLink {
  int link = -1;
  int finger = -1;
  std::vector<ChainJoint> chain;
  double safe_until = 0;  // closing time up to which the link certainly stays clear
  bool touched = false;
};

}  // namespace

// Hot kernel (bench_closing): every articulated closing; the conservative-advancement loop
// keeps its moving links and rates in reused buffers and locals.
void close_articulated(const HandModel& hand, const geometry::TriangleMesh& object,
                       const geometry::MeshBvh& bvh, const Pose& base_in_object,
                       const std::vector<int>& entries, const ClosingSettings& s,
                       ClosingResult& r) {
  const auto& K = hand.kinematics;
  const int nq = K.dof();
  std::vector<double>& q = r.q;
  // Per-closing buffers, reused across calls (the closing runs once per candidate).
  thread_local std::vector<double> rate, q0, speed;  // reused: hot kernel (bench_closing)
  thread_local std::vector<char> active;  // reused: hot kernel (bench_closing)
  thread_local std::vector<int> path;     // reused: hot kernel (bench_closing)
  // pool: its first n_links entries are this closing's
  thread_local std::vector<MovingLink> pool;  // reused: hot kernel (bench_closing)
  rate.assign(nq, 0.0);
  for (int e : entries)
    rate[hand.closing[e].q_index] = hand.closing[e].direction * hand.closing[e].ratio;
  auto lower = [&](int i) {
    const auto& J = K.joints[K.q_joints[i]];
    return J.has_position_limits ? J.lower : -std::numeric_limits<double>::infinity();
  };
  auto upper = [&](int i) {
    const auto& J = K.joints[K.q_joints[i]];
    return J.has_position_limits ? J.upper : std::numeric_limits<double>::infinity();
  };
  auto room = [&](int i) {  // closing time left until q_i's limit
    if (rate[i] == 0) return 0.0;
    const double left = rate[i] > 0 ? upper(i) - q[i] : q[i] - lower(i);
    return std::max(0.0, left) / std::abs(rate[i]);
  };
  active.assign(nq, 0);
  for (int i = 0; i < nq; ++i) active[i] = rate[i] != 0 && room(i) > 0;

  // Links moved by a closing joint, with their chains and speed bounds.
  std::size_t n_links = 0;
  for (std::size_t l = 0; l < K.links.size(); ++l) {
    if (n_links == pool.size()) pool.emplace_back();
    MovingLink& m = pool[n_links];
    m.chain.clear();
    m.safe_until = 0;
    m.touched = false;
    m.link = static_cast<int>(l);
    robot::joint_path(K, -1, static_cast<int>(l), path);  // root → link
    for (const int j : path) {
      const auto& J = K.joints[j];
      ChainJoint c;
      c.joint = j;
      if (J.type != robot::JointType::kFixed) {
        const robot::JointDriver d = K.driver(j);
        c.q = d.q;
        c.gain = d.gain;
      }
      m.chain.push_back(c);
    }
    bool moves = false;
    for (const auto& c : m.chain) moves |= c.q >= 0 && rate[c.q] != 0;
    if (!moves) continue;
    double extent = 0;  // farthest point of the link's geometry from the link frame's origin
    for (const auto& g : K.links[l].collision) {
      if (!is_round(g)) {
        throw InputError("hand '" + hand.name + "': link '" + K.links[l].name +
                         "' is moved by a closing joint and has box/cylinder/mesh collision "
                         "geometry; articulated fingers need <capsule> or <sphere> geometry");
      }
      const Capsule c = world_capsule(Pose::Identity(), g);
      extent = std::max(extent, std::max(c.p0.norm(), c.p1.norm()) + c.r);
    }
    if (K.links[l].collision.empty()) continue;  // nothing to touch with
    // reach of chain joint k: extent + the offsets (and prismatic travel) of the joints after it.
    double tail = extent;
    for (int k = static_cast<int>(m.chain.size()) - 1; k >= 0; --k) {
      const auto& J = K.joints[m.chain[k].joint];
      m.chain[k].reach = J.type == robot::JointType::kPrismatic ? 1.0 : tail;
      tail += J.origin.translation().norm();
      if (J.type == robot::JointType::kPrismatic)
        tail += std::max(std::abs(J.lower), std::abs(J.upper));
    }
    m.finger = -1;
    const int root = finger_root(K, hand.palm_link, m.link);
    const std::string& finger_name = root >= 0 ? K.links[root].name : K.links[l].name;
    for (std::size_t f = 0; f < r.finger_names.size(); ++f) {
      if (r.finger_names[f] == finger_name) m.finger = static_cast<int>(f);
    }
    if (m.finger < 0) {
      m.finger = static_cast<int>(r.finger_names.size());
      r.finger_names.push_back(finger_name);
    }
    ++n_links;
  }
  const std::span<MovingLink> links(pool.data(), n_links);
  r.finger_touched.assign(r.finger_names.size(), false);
  r.finger_travel.assign(r.finger_names.size(), 0.0);
  q0.assign(q.begin(), q.end());

  // Pose of a moving link in the object frame, from its own chain only (a step refreshes one
  // or two links, far cheaper than the whole hand's forward kinematics).
  auto link_pose = [&](const MovingLink& m) {
    Pose T = base_in_object;
    for (const auto& c : m.chain) {
      const auto& J = K.joints[c.joint];
      T = T * J.origin;
      if (J.type == robot::JointType::kRevolute || J.type == robot::JointType::kContinuous) {
        T.linear() =
            T.linear() * Eigen::AngleAxisd(K.joint_value(c.joint, q), J.axis).toRotationMatrix();
      } else if (J.type == robot::JointType::kPrismatic) {
        T.translation() += T.linear() * (K.joint_value(c.joint, q) * J.axis);
      }
    }
    return T;
  };
  const double tol = s.contact_tolerance;
  const double cap = 0.05;  // m: distances beyond this are not needed at all
  // m: beyond this a lower bound serves (exact near contact, where it matters)
  const double kExactBelow = std::max(2e-4, 4 * tol);
  double tau = 0;
  int steps = 0;
  speed.assign(links.size(), 0.0);
  while (steps < s.max_steps) {
    bool any = false;
    for (std::size_t i = 0; i < links.size(); ++i) {
      double v = 0;
      for (const auto& c : links[i].chain) {
        if (c.q >= 0 && active[c.q]) v += std::abs(c.gain * rate[c.q]) * c.reach;
      }
      speed[i] = v;
      any |= v > 0;
    }
    if (!any) break;
    // Refresh the links whose certified-free interval ended.
    bool stopped = false;
    for (std::size_t i = 0; i < links.size(); ++i) {
      auto& m = links[i];
      if (speed[i] == 0 || m.safe_until > tau) continue;
      ++steps;
      const Pose P = link_pose(m);
      CapsuleDistance best;
      best.distance = cap;
      for (const auto& g : K.links[m.link].collision) {
        const Capsule c = world_capsule(P, g);
        const auto d =
            capsule_mesh_distance(c.p0, c.p1, c.r, object, bvh, best.distance, kExactBelow);
        if (d.distance < best.distance) best = d;
      }
      if (best.triangle != geometry::ClosestPoint::kNoTriangle && best.distance <= tol) {
        HandContact hc;
        hc.point = best.on_mesh;
        Vec3 n = best.on_mesh - best.on_axis;
        hc.normal =
            n.norm() > 1e-12 ? Vec3(n.normalized()) : Vec3(-object.face_normal(best.triangle));
        hc.link = m.link;
        hc.finger = m.finger;
        hc.soft = true;
        r.contacts.push_back(hc);
        m.touched = true;
        r.finger_touched[m.finger] = true;
        for (const auto& c : m.chain) {
          if (c.q >= 0 && active[c.q]) {
            active[c.q] = 0;
            stopped = true;
          }
        }
      } else {
        m.safe_until = tau + (best.distance - 0.5 * tol) / speed[i];
      }
    }
    if (stopped) continue;  // speeds changed
    double next = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < links.size(); ++i) {
      if (speed[i] > 0) next = std::min(next, links[i].safe_until);
    }
    for (int i = 0; i < nq; ++i) {
      if (active[i]) next = std::min(next, tau + room(i));
    }
    if (!std::isfinite(next)) next = tau + 2 * M_PI;  // unlimited joints: one turn at most
    const double dt = next - tau;
    for (int i = 0; i < nq; ++i) {
      if (!active[i]) continue;
      const double left = room(i);
      if (left <= dt) {
        q[i] = rate[i] > 0 ? upper(i) : lower(i);
        active[i] = 0;
      } else {
        q[i] += rate[i] * dt;
      }
    }
    tau = next;
  }
  r.steps = steps;
  for (const auto& m : links) {
    for (const auto& c : m.chain) {
      if (c.q >= 0 && rate[c.q] != 0) {
        r.finger_travel[m.finger] = std::max(r.finger_travel[m.finger], std::abs(q[c.q] - q0[c.q]));
      }
    }
  }
}

}  // namespace pickplan::hand::detail
