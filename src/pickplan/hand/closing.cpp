#include "pickplan/hand/closing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "pickplan/core/deadline.hpp"

namespace pickplan::hand {
namespace {

using geometry::Aabb;

// A convex polygon with a small fixed capacity (a triangle clipped by up to 6 planes).
struct Poly {
  std::array<Vec3, 12> v;
  int n = 0;
};

// Keeps the part of `p` with dot(x, a) <= b.
void clip(Poly& p, const Vec3& a, double b) {
  Poly out;
  for (int i = 0; i < p.n; ++i) {
    const Vec3& x = p.v[i];
    const Vec3& y = p.v[(i + 1) % p.n];
    const double dx = x.dot(a) - b, dy = y.dot(a) - b;
    if (dx <= 0) out.v[out.n++] = x;
    if ((dx < 0 && dy > 0) || (dx > 0 && dy < 0)) out.v[out.n++] = x + (dx / (dx - dy)) * (y - x);
    if (out.n >= 11) break;
  }
  p = out;
}

struct Box {
  Vec3 c;
  Eigen::Matrix3d R;  // columns: box axes in the object frame
  Vec3 h;             // half sizes
};

Box world_box(const Pose& link_in_object, const robot::Geometry& g) {
  const Pose T = link_in_object * g.origin;
  return {T.translation(), T.linear(), 0.5 * g.size};
}

Aabb box_aabb(const Box& b) {
  const Vec3 e = b.R.cwiseAbs() * b.h;
  Aabb a;
  a.extend(b.c - e);
  a.extend(b.c + e);
  return a;
}

// Does the box intersect the object surface? (a triangle clipped to the box is non-empty)
bool box_hits_object(const Box& b, const geometry::TriangleMesh& m, const geometry::MeshBvh& bvh) {
  bool hit = false;
  const double shrink = 1e-9;
  // Node culling: separating axes of the node's box (world axes) and of the oriented box.
  const Aabb bb = box_aabb(b);
  auto node_test = [&](const Vec3& lo, const Vec3& hi) {
    if ((lo.array() > bb.max.array()).any() || (hi.array() < bb.min.array()).any()) return false;
    const Vec3 c = 0.5 * (lo + hi) - b.c, e = 0.5 * (hi - lo);
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = b.R.col(k);
      if (std::abs(a.dot(c)) > b.h[k] + e.dot(a.cwiseAbs())) return false;
    }
    return true;
  };
  bvh.for_each_in(node_test, [&](std::uint32_t f) {
    // Separating axes of the box first (cheap), then the exact clip.
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = b.R.col(k);
      const double c = a.dot(b.c);
      const double x0 = a.dot(m.corner(f, 0)) - c, x1 = a.dot(m.corner(f, 1)) - c,
                   x2 = a.dot(m.corner(f, 2)) - c;
      if (std::min({x0, x1, x2}) > b.h[k] || std::max({x0, x1, x2}) < -b.h[k]) return true;
    }
    Poly p;
    for (int k = 0; k < 3; ++k) p.v[p.n++] = m.corner(f, k);
    for (int k = 0; k < 3 && p.n > 0; ++k) {
      const Vec3 a = b.R.col(k);
      clip(p, a, a.dot(b.c) + b.h[k] - shrink);
      if (p.n > 0) clip(p, -a, -a.dot(b.c) + b.h[k] - shrink);
    }
    if (p.n > 0) hit = true;
    return !hit;
  });
  return hit;
}

struct Finger {
  int link = -1;
  int joint = -1;    // the joint that moves it
  int q_index = -1;  // the driving independent joint
  double gain = 1;   // d(joint value)/d(q)
  double dir = 1;    // closing direction of q
};

}  // namespace

ClosingResult close_hand(const HandModel& hand, const geometry::TriangleMesh& object,
                         const geometry::MeshBvh& bvh, const Pose& tcp_in_object,
                         const ClosingSettings& s) {
  Stopwatch clock;
  const auto& K = hand.kinematics;
  std::vector<double> q = hand.preshape(s.preshape);
  robot::RobotData data(K);
  robot::forward_kinematics(K, data, q);
  // Object frame ← hand base frame: tcp_in_object = base_in_object * palm_in_base * tcp.
  const Pose base_in_object =
      tcp_in_object * (data.link_poses[hand.palm_link] * hand.tcp).inverse();

  // Fingers: links moved by a closing joint or a joint mimicking one.
  std::vector<Finger> fingers;
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    const auto& J = K.joints[j];
    const int lead = J.mimic ? J.mimic->joint : static_cast<int>(j);
    const int qi = K.joints[lead].q_index;
    for (const auto& c : hand.closing) {
      if (c.q_index != qi || qi < 0) continue;
      if (J.type != robot::JointType::kPrismatic) {
        throw InputError("hand '" + hand.name + "': joint '" + J.name +
                         "' is not prismatic; the closing simulation handles parallel jaws only "
                         "so far");
      }
      fingers.push_back({J.child_link, static_cast<int>(j), qi, J.mimic ? J.mimic->multiplier : 1.0,
                         c.direction});
    }
  }
  if (fingers.empty()) throw InputError("hand '" + hand.name + "': no finger is moved by closing");

  ClosingResult r;
  r.q = q;
  // Collision of the opened hand.
  for (std::size_t l = 0; l < K.links.size() && !r.collision; ++l) {
    for (const auto& g : K.links[l].collision) {
      if (g.kind != robot::Geometry::Kind::kBox) {
        throw InputError("hand '" + hand.name + "': link '" + K.links[l].name +
                         "' has non-box collision geometry; the closing simulation needs boxes");
      }
      if (box_hits_object(world_box(base_in_object * data.link_poses[l], g), object, bvh)) {
        r.collision = true;
        r.collision_link = K.links[l].name;
        break;
      }
    }
  }

  std::vector<double> travel_per_q(K.dof(), std::numeric_limits<double>::infinity());
  for (std::size_t fi = 0; fi < fingers.size(); ++fi) {
    const Finger& F = fingers[fi];
    const auto& J = K.joints[F.joint];
    // Motion of the finger per unit of q in the closing direction, object frame.
    const Vec3 axis_obj = (base_in_object * data.joint_frames[F.joint]).linear() * J.axis;
    const Vec3 move = axis_obj * (F.gain * F.dir);
    const double speed = move.norm();
    const Vec3 u = move / speed;
    // Travel limit: to the joint limit in the closing direction.
    const double qv = q[F.q_index];
    const auto& lead = K.joints[K.q_joints[F.q_index]];
    const double q_room = F.dir < 0 ? qv - lead.lower : lead.upper - qv;
    const double s_max = std::max(0.0, q_room) * speed;
    double best = std::numeric_limits<double>::infinity();
    struct Touch {
      HandContact c;
      double s;
      bool facing;  // the triangle faces the pad
    };
    std::vector<Touch> touch;  // clipped-polygon vertices: candidate contact points
    for (const auto& g : K.links[F.link].collision) {
      const Box b = world_box(base_in_object * data.link_poses[F.link], g);
      // Leading face: the box axis most aligned with u must be the motion direction.
      int k = 0;
      for (int i = 1; i < 3; ++i) {
        if (std::abs(b.R.col(i).dot(u)) > std::abs(b.R.col(k).dot(u))) k = i;
      }
      const double align = b.R.col(k).dot(u);
      if (std::abs(std::abs(align) - 1.0) > 1e-9) {
        throw InputError("hand '" + hand.name + "': finger '" + K.links[F.link].name +
                         "' does not move along a face normal of its box");
      }
      const Vec3 n = align > 0 ? Vec3(b.R.col(k)) : Vec3(-b.R.col(k));
      const Vec3 face_c = b.c + b.h[k] * n;
      const int a1 = (k + 1) % 3, a2 = (k + 2) % 3;
      const Vec3 e1 = b.R.col(a1), e2 = b.R.col(a2);
      const double h1 = b.h[a1], h2 = b.h[a2];
      // Swept region: the face rectangle moved over [-(box depth), s_max] along u.
      Aabb sweep;
      for (int c1 : {-1, 1}) {
        for (int c2 : {-1, 1}) {
          const Vec3 corner = face_c + c1 * h1 * e1 + c2 * h2 * e2;
          sweep.extend(corner - 2 * b.h[k] * u);
          sweep.extend(corner + s_max * u);
        }
      }
      // Lower bound of the travel s over a box: nearest-first search, pruned by `best`.
      auto bound = [&](const Vec3& lo, const Vec3& hi) {
        const Vec3 c = 0.5 * (lo + hi), e = 0.5 * (hi - lo);
        return (c - face_c).dot(u) - e.dot(u.cwiseAbs());
      };
      bvh.for_each_overlap_ordered(sweep, bound, [&](std::uint32_t f) -> double {
        // Cheap rejection against the swept prism's slabs before clipping.
        const Vec3 &A = object.corner(f, 0), &B = object.corner(f, 1), &C = object.corner(f, 2);
        auto range = [&](const Vec3& axis, double& lo, double& hi) {
          const double c0 = axis.dot(face_c);
          const double x0 = axis.dot(A) - c0, x1 = axis.dot(B) - c0, x2 = axis.dot(C) - c0;
          lo = std::min({x0, x1, x2});
          hi = std::max({x0, x1, x2});
        };
        double lo, hi;
        range(e1, lo, hi);
        if (lo > h1 || hi < -h1) return best + s.patch_tolerance;
        range(e2, lo, hi);
        if (lo > h2 || hi < -h2) return best + s.patch_tolerance;
        range(u, lo, hi);
        if (lo > s_max + s.patch_tolerance || hi < -2 * b.h[k] || lo > best + s.patch_tolerance) {
          return best + s.patch_tolerance;
        }
        Poly p;
        for (int c = 0; c < 3; ++c) p.v[p.n++] = object.corner(f, c);
        clip(p, e1, e1.dot(face_c) + h1);
        if (p.n) clip(p, -e1, -e1.dot(face_c) + h1);
        if (p.n) clip(p, e2, e2.dot(face_c) + h2);
        if (p.n) clip(p, -e2, -e2.dot(face_c) + h2);
        if (p.n) clip(p, -u, -u.dot(face_c) + 2 * b.h[k]);  // not behind the pad's back face
        for (int i = 0; i < p.n; ++i) {
          const double sv = (p.v[i] - face_c).dot(u);
          best = std::min(best, sv);
          // Only faces turned toward the pad can be touched first (edge points shared with a
          // side face also belong to a facing triangle), and their normal is the contact's.
          if (sv <= s_max + s.patch_tolerance && sv <= best + s.patch_tolerance) {
            touch.push_back({{p.v[i], -object.face_normal(f), F.link, static_cast<int>(fi), false},
                             sv,
                             object.face_normal(f).dot(u) < -1e-9});
          }
        }
        return best + s.patch_tolerance;
      });
    }
    const bool touched = std::isfinite(best) && best <= s_max;
    const double travel = touched ? std::max(0.0, best) : s_max;
    r.finger_travel.push_back(travel);
    r.finger_touched.push_back(touched);
    if (best < 0) {  // the pad starts inside the object
      r.collision = true;
      if (r.collision_link.empty()) r.collision_link = K.links[F.link].name;
    }
    travel_per_q[F.q_index] = std::min(travel_per_q[F.q_index], travel / speed);
    if (!touched) continue;
    // Touching points: within tolerance of the first contact; their position moves with the
    // pad only along u, so the patch is their 2-D hull in the plane ⟂ u (monotone chain).
    std::vector<HandContact> pts;
    const Touch* first = nullptr;
    for (int pass = 0; pass < 2 && pts.empty(); ++pass) {  // facing triangles first
      for (const auto& t : touch) {
        if (t.s <= best + s.patch_tolerance && (t.facing || pass == 1)) {
          pts.push_back(t.c);
          if (first == nullptr || t.s < first->s) first = &t;
        }
      }
    }
    // Exact 2-D hull on a 1 nm integer grid in the plane ⟂ u (monotone chain): rounding
    // merges the copies of a point that neighbouring triangles produce and makes collinear
    // points exactly collinear.
    const Vec3 t1 = u.unitOrthogonal(), t2 = u.cross(t1);
    struct P2 {
      std::int64_t x, y;
      std::size_t i;
    };
    std::vector<P2> grid;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      grid.push_back(
          {std::llround(pts[i].point.dot(t1) * 1e9), std::llround(pts[i].point.dot(t2) * 1e9), i});
    }
    std::sort(grid.begin(), grid.end(),
              [](const P2& a, const P2& b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
    grid.erase(std::unique(grid.begin(), grid.end(),
                           [](const P2& a, const P2& b) { return a.x == b.x && a.y == b.y; }),
               grid.end());
    auto cross = [](const P2& o, const P2& a, const P2& b) {
      return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
    };
    std::vector<P2> chain;
    if (grid.size() >= 3) {
      for (int pass = 0; pass < 2; ++pass) {
        const std::size_t start = chain.size();
        for (std::size_t i = 0; i < grid.size(); ++i) {
          const P2& c = pass == 0 ? grid[i] : grid[grid.size() - 1 - i];
          while (chain.size() >= start + 2 &&
                 cross(chain[chain.size() - 2], chain.back(), c) <= 0) {
            chain.pop_back();
          }
          chain.push_back(c);
        }
        chain.pop_back();
      }
    }
    std::vector<HandContact> hull;
    for (const auto& c : chain) hull.push_back(pts[c.i]);
    double area2 = 0;  // twice the hull's area, m²
    for (std::size_t i = 1; i + 1 < chain.size(); ++i) {
      area2 += static_cast<double>(cross(chain[0], chain[i], chain[i + 1])) * 1e-18;
    }
    if (hull.size() >= 3 && area2 > 2 * s.min_patch_area) {
      const std::size_t keep = std::min<std::size_t>(
          hull.size(), static_cast<std::size_t>(std::max(3, s.max_patch_points)));
      for (std::size_t i = 0; i < keep; ++i) r.contacts.push_back(hull[i * hull.size() / keep]);
    } else {  // a single touch (or a line): one soft-finger contact at the first point
      HandContact one = first->c;
      one.soft = true;
      r.contacts.push_back(one);
    }
  }
  for (int i = 0; i < K.dof(); ++i) {
    if (std::isfinite(travel_per_q[i])) {
      for (const auto& c : hand.closing) {
        if (c.q_index == i) r.q[i] = q[i] + c.direction * travel_per_q[i];
      }
    }
  }
  int touched = 0;
  for (bool t : r.finger_touched) touched += t;
  r.status = touched >= 2 ? Status::kOk : Status::kNoResult;
  r.time_s = clock.seconds();
  return r;
}

}  // namespace pickplan::hand
