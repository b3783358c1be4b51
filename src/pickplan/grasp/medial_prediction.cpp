#include "pickplan/grasp/detail/medial_prediction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pickplan/hand/distance.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::grasp::detail {
namespace {
constexpr double kStepLength = 0.016;  // m: largest motion of a capsule point per closing step
constexpr int kBisections = 5;         // refinements of a touch found between two steps

// Pose of a finger link in the palm frame at q.
void chain_pose(const ClosingLink& cl, const std::vector<double>& q, Eigen::Matrix3d& R, Vec3& t) {
  R.setIdentity();
  t.setZero();
  for (const auto& c : cl.chain) {
    t += R * c.t;
    R = R * c.R;
    if (c.type == 0 || c.q < 0) continue;
    const double v = c.gain * q[c.q] + c.offset;
    if (c.type == 1) {
      R = R * Eigen::AngleAxisd(v, c.axis).toRotationMatrix();
    } else {
      t += R * (v * c.axis);
    }
  }
}

// The fingers of the hand: per moving link with round collision geometry, its chain from the
// palm and its capsules, grouped by the link where the chain leaves the palm. False when a
// moving link has other geometry (the driver needs round fingers: nothing to predict).
bool collect_fingers(const HandModel& hand, ClosingModel& m) {
  const auto& K = hand.kinematics;
  std::vector<int> finger_of_root(K.links.size(), -1);
  std::vector<int> path;
  for (std::size_t l = 0; l < K.links.size(); ++l) {
    if (!robot::joint_path(K, hand.palm_link, static_cast<int>(l), path)) continue;
    const int root = hand::finger_root(K, hand.palm_link, static_cast<int>(l));
    ClosingLink cl;
    for (auto it = path.rbegin(); it != path.rend(); ++it) {  // link → palm
      const int j = *it;
      const auto& J = K.joints[j];
      ChainStep c;
      c.R = J.origin.linear();
      c.t = J.origin.translation();
      c.axis = J.axis;
      if (J.type == robot::JointType::kRevolute || J.type == robot::JointType::kContinuous)
        c.type = 1;
      else if (J.type == robot::JointType::kPrismatic)
        c.type = 2;
      if (c.type != 0) {
        c.q = K.joints[J.mimic ? J.mimic->joint : j].q_index;
        if (J.mimic) c.gain = J.mimic->multiplier, c.offset = J.mimic->offset;
        if (c.q >= 0 && m.rate[c.q] != 0) cl.qs.push_back(c.q);
      }
      cl.chain.push_back(c);
    }
    if (cl.qs.empty() || K.links[l].collision.empty()) continue;
    std::reverse(cl.chain.begin(), cl.chain.end());  // palm → link
    for (const auto& g : K.links[l].collision) {
      if (g.kind != robot::Geometry::Kind::kCapsule && g.kind != robot::Geometry::Kind::kSphere)
        return false;  // the driver needs round fingers (it throws); nothing to predict
      const double half = g.kind == robot::Geometry::Kind::kCapsule ? 0.5 * g.length : 0.0;
      Vec3 a = g.origin * Vec3(0, 0, -half), b = g.origin * Vec3(0, 0, half);
      if (a.norm() > b.norm()) std::swap(a, b);  // base end nearer the link's joint
      cl.segments.emplace_back(a, b);
      cl.radii.push_back(g.radius);
    }
    if (finger_of_root[root] < 0) {
      finger_of_root[root] = static_cast<int>(m.fingers.size());
      m.fingers.emplace_back();
    }
    auto& f = m.fingers[finger_of_root[root]];
    for (int q : cl.qs)
      if (std::find(f.qs.begin(), f.qs.end(), q) == f.qs.end()) f.qs.push_back(q);
    f.links.push_back(std::move(cl));
  }
  return true;
}

// A finger's capsules at the preshape (TCP frame: boxes, fronts for the approach rays), its
// closing step (kStepLength of capsule motion) and the speed bound per joint. False when the
// finger cannot move or would need too many steps.
bool finger_motion(ClosingModel& m, const Pose& tcp_inv, ClosingFinger& f) {
  // Sweep boxes of the capsules: each half of a capsule's axis bounded, grown by its radius.
  Eigen::Matrix3d R;
  Vec3 t;
  double tau_max = 0;
  for (int q : f.qs)
    tau_max = std::max(
        tau_max, (m.rate[q] > 0 ? m.hi[q] - m.q0[q] : m.q0[q] - m.lo[q]) / std::abs(m.rate[q]));
  std::vector<double> q1 = m.q0;
  const double dt = 1e-4;
  for (int q : f.qs) q1[q] += m.rate[q] * dt;
  double speed = 0;
  for (const auto& cl : f.links) {
    chain_pose(cl, m.q0, R, t);
    Eigen::Matrix3d R1;
    Vec3 t1;
    chain_pose(cl, q1, R1, t1);
    for (std::size_t g = 0; g < cl.segments.size(); ++g) {
      const Vec3 a = tcp_inv * (R * cl.segments[g].first + t);
      const Vec3 b = tcp_inv * (R * cl.segments[g].second + t);
      // Points of the capsule's front (toward the approach) over its footprint (the
      // stadium it covers across the approach): along the axis at most half a radius apart
      // across the approach, the axis itself and twelve directions 0.95 radius off it; each
      // at the capsule's front height there (the highest of its spheres over that point, 256
      // along the axis). A wall met between them is found by predict_closing's conservative
      // advancement (from the boxes' early estimate).
      const double r = cl.radii[g];
      m.capsules.push_back({a, b, r});
      for (int half = 0; half < 2; ++half) {  // each half's bounds, grown by the radius
        const Vec3 u = half == 0 ? a : Vec3(0.5 * (a + b));
        const Vec3 v = half == 0 ? Vec3(0.5 * (a + b)) : b;
        m.capsule_boxes.push_back(
            {u.cwiseMin(v) - Vec3::Constant(r), u.cwiseMax(v) + Vec3::Constant(r)});
      }
      const double proj = std::hypot(b.x() - a.x(), b.y() - a.y());
      const int n_axis = static_cast<int>(std::ceil(proj / (0.5 * r))) + 1;
      auto front = [&](double x, double y) {
        double h = -std::numeric_limits<double>::infinity();
        for (int k = 0; k <= 256; ++k) {
          const Vec3 c = a + (k / 256.0) * (b - a);
          const double q = r * r - (x - c.x()) * (x - c.x()) - (y - c.y()) * (y - c.y());
          if (q >= 0) h = std::max(h, c.z() + std::sqrt(q));
        }
        return h;
      };
      for (int k = 0; k < n_axis; ++k) {
        const Vec3 c = a + (n_axis > 1 ? k / (n_axis - 1.0) : 0.0) * (b - a);
        for (int j = -1; j < 12; ++j) {
          const double ang = j * M_PI / 6, off = j < 0 ? 0.0 : 0.95 * r;
          const double x = c.x() + off * std::cos(ang), y = c.y() + off * std::sin(ang);
          m.approach_points.emplace_back(x, y, front(x, y));
        }
      }
      // The leading line lies a radius off the axis: 1.5 × the ends' speed bounds it for
      // links longer than two radii.
      for (const Vec3* e : {&cl.segments[g].first, &cl.segments[g].second})
        speed = std::max(speed, 1.5 * ((R1 * *e + t1) - (R * *e + t)).norm() / dt);
    }
  }
  if (!(speed > 0) || !(tau_max > 0) || !std::isfinite(tau_max)) return false;
  f.step = kStepLength / speed;
  f.max_steps = static_cast<int>(std::ceil(tau_max / f.step)) + 1;
  if (f.max_steps > 100000) return false;
  // Each joint's share of that speed: once some joints stop (a proximal link touched), the
  // others' steps grow to the same bound on capsule motion.
  for (int q : f.qs) {
    std::vector<double> qq = m.q0;
    qq[q] += m.rate[q] * dt;
    double v = 0;
    for (const auto& cl : f.links) {
      chain_pose(cl, m.q0, R, t);
      Eigen::Matrix3d R1;
      Vec3 t1;
      chain_pose(cl, qq, R1, t1);
      for (std::size_t g = 0; g < cl.segments.size(); ++g)
        for (const Vec3* e : {&cl.segments[g].first, &cl.segments[g].second})
          v = std::max(v, 1.5 * ((R1 * *e + t1) - (R * *e + t)).norm() / dt);
    }
    f.q_speed.push_back(v);
  }
  return true;
}

}  // namespace

ClosingModel closing_model(const HandModel& hand, const std::string& preshape) {
  ClosingModel m;
  const auto& K = hand.kinematics;
  if (hand.palm_link < 0 || hand.closing.empty()) return m;
  m.q0 = hand.preshape(preshape);
  if (static_cast<int>(m.q0.size()) != K.dof()) return m;
  const int nq = K.dof();
  m.rate.assign(nq, 0.0);
  std::vector<int> entries;
  const auto sem = hand.preshape_semantics.find(preshape);
  if (sem != hand.preshape_semantics.end()) entries = sem->second.close;
  if (entries.empty())
    for (std::size_t e = 0; e < hand.closing.size(); ++e) entries.push_back(static_cast<int>(e));
  for (int e : entries) {
    const auto& cj = hand.closing[e];
    m.rate[cj.q_index] = cj.direction * cj.ratio;
    // Only revolute fingers are predicted (parallel jaws have their exact sweeps).
    if (K.joints[K.q_joints[cj.q_index]].type == robot::JointType::kPrismatic) return m;
  }
  m.lo.assign(nq, -1e9);
  m.hi.assign(nq, 1e9);
  for (int i = 0; i < nq; ++i) {
    const auto& J = K.joints[K.q_joints[i]];
    if (J.has_position_limits) m.lo[i] = J.lower, m.hi[i] = J.upper;
  }
  if (!collect_fingers(hand, m)) return m;
  if (m.fingers.size() < 2) return m;
  const Pose tcp_inv = hand.tcp.inverse();  // palm frame → TCP frame
  m.palm_boxes = hand_shape(hand, preshape).palm;
  for (auto& f : m.fingers) {
    if (!finger_motion(m, tcp_inv, f)) return m;
  }
  m.ok = true;
  return m;
}

namespace {

// Hot kernel (bench_grasps): every articulated proposal of the medial planners runs it; the
// stepping loop shares its ray packets and per-link state in the ClosingPrediction scratch.
// The closing from TCP depth d on the approach line through `start` (frame X, Y, Z), with the
// palm resting on the part (its box `palm_box`) or not (nullptr); then the force closure test.
PredictFail predict_at(const ObjectContext& obj, const HandModel& hand, const ClosingModel& m,
                       ClosingPrediction& w, const Vec3& start, const Vec3& X, const Vec3& Y,
                       const Vec3& Z, double friction, double d, const TcpBox* palm_box) {
  const double L = obj.mesh.bounds().diagonal() + 1.0;
  const bool palm_first = palm_box != nullptr;
  const TcpBox* first = palm_box;
  w.contacts.clear();
  const double gamma = hand.contact == hand::ContactKind::kSoftFinger ? hand.torsional_friction : 0;
  auto add = [&](const Vec3& p, const Vec3& inward, bool soft) {
    quality::Contact c;
    c.point = p;
    c.normal = inward;
    c.friction = friction;
    if (soft && gamma > 0) {
      c.model = quality::ContactModel::kSoftFinger;
      c.torsional_friction = gamma;
    }
    w.contacts.push_back(c);
  };
  // The palm resting on the part: a patch (four point contacts at the corners of the touching
  // region) when the facets within 10 µm span an area; else one soft contact whose normal the
  // driver takes from one of the facets meeting there, so every one of them is tried below.
  PrismHit palm_hit;
  int palm_contact = -1;
  if (palm_first && first != nullptr) {
    const TcpBox& b = *first;
    palm_hit =
        prism_sweep(obj,
                    {.origin = start, .u = X, .v = Y, .w = Z, .u0 = b.lo.x(), .u1 = b.hi.x(),
                     .v0 = b.lo.y(), .v1 = b.hi.y(), .w_min = -L, .w_max = L, .tolerance = 1e-5},
                    1e-9);
    const auto& h = palm_hit;
    if (h.found && h.n_facets > 0) {
      const double ex = h.hi.x() - h.lo.x(), ey = h.hi.y() - h.lo.y();
      if (ex > 1e-3 && ey > 1e-3) {
        for (int c = 0; c < 4; ++c)
          add(start + ((c & 1) ? h.hi.x() : h.lo.x()) * X + ((c & 2) ? h.hi.y() : h.lo.y()) * Y +
                  h.w * Z,
              -h.normal, false);
      } else {
        palm_contact = static_cast<int>(w.contacts.size());
        add(start + 0.5 * (h.lo.x() + h.hi.x()) * X + 0.5 * (h.lo.y() + h.hi.y()) * Y + h.w * Z,
            -h.facets[0], true);
      }
    }
  }
  // The closing, finger by finger (their chains are independent).
  Pose tcp = Pose::Identity();
  tcp.linear().col(0) = X;
  tcp.linear().col(1) = Y;
  tcp.linear().col(2) = Z;
  tcp.translation() = start + d * Z;
  const Pose palm = tcp * hand.tcp.inverse();
  const Eigen::Matrix3d PR = palm.linear();
  const Vec3 Pt = palm.translation();
  const int nq = static_cast<int>(m.q0.size());
  w.q = m.q0;
  w.stopped.assign(nq, 0);
  int fingers_touched = 0;
  const int nf = static_cast<int>(m.fingers.size());
  Eigen::Matrix3d R;
  Vec3 t;
  // Capsule g of link cl at q, object frame.
  auto seg = [&](const ClosingLink& cl, std::size_t g, const std::vector<double>& q, Vec3& a,
                 Vec3& b) {
    chain_pose(cl, q, R, t);
    a = PR * (R * cl.segments[g].first + t) + Pt;
    b = PR * (R * cl.segments[g].second + t) + Pt;
  };
  // Does the capsule (now a → b, radius r; before pa → pb) touch the object: one packet of
  // rays along five lines of the front half of its cylinder (0°, ±45°, ±90° from its motion),
  // from its tip out through its cap (apex and 45° toward the motion), and along the paths of
  // four points of its axis since the last step (a quarter, half, three quarters, the tip; on
  // by a radius), which catch thin parts the capsule passed over within the step.
  auto probe = [&](const Vec3& a, const Vec3& b, const Vec3& pa, const Vec3& pb, double r) {
    geometry::RayHit none;
    Vec3 axis = b - a;
    const double len = axis.norm();
    if (len < 1e-12) return none;
    axis /= len;
    const Vec3 motion = 0.5 * (a + b) - 0.5 * (pa + pb);
    Vec3 mv = motion - motion.dot(axis) * axis;
    if (mv.norm() < 1e-12) return none;
    mv.normalize();
    const Vec3 side = axis.cross(mv);
    auto& rays = w.probe_rays;
    rays.clear();
    geometry::Ray ray;
    ray.tmin = 0;
    ray.dir = axis;
    ray.tmax = len;
    for (const double sd : {0.0, M_SQRT1_2, -M_SQRT1_2, 1.0, -1.0}) {
      ray.origin = a + r * (std::sqrt(std::max(0.0, 1 - sd * sd)) * mv + sd * side);
      rays.push_back(ray);
    }
    ray.origin = b;
    ray.tmax = r;
    rays.push_back(ray);
    ray.dir = (axis + mv).normalized();
    rays.push_back(ray);
    for (const double f : {0.25, 0.5, 0.75, 1.0}) {
      const Vec3 from = pa + f * (pb - pa), to = a + f * (b - a);
      const Vec3 path = to - from;
      if (path.norm() < 1e-12) continue;
      ray.origin = from;
      ray.dir = path.normalized();
      ray.tmax = path.norm() + r;
      rays.push_back(ray);
    }
    w.probe_hits.resize(rays.size());
    obj.rays.intersect(rays, w.probe_hits);
    for (const auto& h : w.probe_hits)
      if (h.hit) return h;
    return none;
  };
  auto at = [&](const ClosingFinger& f, double frac) {  // q between the last two steps
    w.q_mid = w.q_prev;
    for (int q : f.qs) w.q_mid[q] = w.q_prev[q] + frac * (w.q[q] - w.q_prev[q]);
  };
  for (int fi = 0; fi < nf; ++fi) {
    if (fingers_touched + (nf - fi) < 2) break;  // too few fingers left to touch
    const auto& f = m.fingers[fi];
    const std::size_t nl = f.links.size();
    w.touched.assign(nl, 0);
    w.hit.resize(nl);
    w.hit_link.resize(nl);
    w.prev_a.resize(nl * 4);
    w.prev_b.resize(nl * 4);
    bool finger_touched = false;
    for (int step = 0; step < 4 * f.max_steps; ++step) {
      w.q_prev = w.q;
      bool moved = false;
      double speed = 0;  // of the joints still moving
      for (std::size_t k = 0; k < f.qs.size(); ++k) {
        const int q = f.qs[k];
        if (!w.stopped[q] && w.q[q] > m.lo[q] && w.q[q] < m.hi[q]) speed += f.q_speed[k];
      }
      const double dtau = speed > 0 ? kStepLength / speed : f.step;
      for (int q : f.qs) {
        if (w.stopped[q]) continue;
        const double qn = std::clamp(w.q[q] + m.rate[q] * dtau, m.lo[q], m.hi[q]);
        moved |= qn != w.q[q];
        w.q[q] = qn;
      }
      if (!moved) break;  // every joint stopped by a touch or at its limit
      // The links (capsules) that touch by the end of this step.
      int n_hit = 0;
      for (std::size_t li = 0; li < nl; ++li) {
        if (w.touched[li]) continue;
        const auto& cl = f.links[li];
        bool moving = false;
        for (int q : cl.qs) moving |= w.q[q] != w.q_prev[q];
        if (!moving) continue;
        for (std::size_t g = 0; g < cl.segments.size() && g < 4; ++g) {
          Vec3 a0, b0, a1, b1;
          seg(cl, g, w.q_prev, a0, b0);
          seg(cl, g, w.q, a1, b1);
          w.prev_a[li * 4 + g] = a0;
          w.prev_b[li * 4 + g] = b0;
          const auto h = probe(a1, b1, a0, b0, cl.radii[g]);
          if (h.hit) {
            w.hit[n_hit] = h;
            w.hit_link[n_hit++] = static_cast<int>(li * 4 + g);
            break;
          }
        }
      }
      if (n_hit == 0) continue;
      // Bisect for the first touch among them.
      double lo_f = 0, hi_f = 1;
      for (int k = 0; k < kBisections; ++k) {
        const double mid = 0.5 * (lo_f + hi_f);
        at(f, mid);
        int n_mid = 0;
        for (int i = 0; i < n_hit; ++i) {
          const int li = w.hit_link[i] / 4, g = w.hit_link[i] % 4;
          Vec3 am, bm;
          seg(f.links[li], g, w.q_mid, am, bm);
          const auto h =
              probe(am, bm, w.prev_a[w.hit_link[i]], w.prev_b[w.hit_link[i]], f.links[li].radii[g]);
          if (h.hit) {
            w.hit[n_mid] = h;
            w.hit_link[n_mid++] = w.hit_link[i];
          }
        }
        if (n_mid > 0) {
          hi_f = mid;
          n_hit = n_mid;
        } else {
          lo_f = mid;
        }
      }
      // The touching link that stops the most joints (a distal link stops its whole finger).
      int pick = 0;
      for (int i = 1; i < n_hit; ++i)
        if (f.links[w.hit_link[i] / 4].qs.size() > f.links[w.hit_link[pick] / 4].qs.size())
          pick = i;
      const int li = w.hit_link[pick] / 4, g = w.hit_link[pick] % 4;
      const auto& cl = f.links[li];
      at(f, hi_f);
      for (int q : f.qs) w.q[q] = w.q_mid[q];  // the joints stand where the touch began
      // The driver's contact normal: from the capsule's axis to the touching point (the face
      // normal only where a face touches squarely; edges and corners push radially).
      Vec3 am, bm;
      seg(cl, g, w.q, am, bm);
      // Where the touch lies: the closest point of the mesh to the capsule's axis (exact), its
      // normal the direction from the axis (as the driver's); the ray hit if that fails.
      const geometry::RayHit& hit = w.hit[pick];
      Vec3 point = hit.point, nrm = Vec3::Zero();
      const auto cd =
          hand::capsule_mesh_distance(am, bm, cl.radii[g], obj.mesh, obj.bvh, 3e-3, 3e-3);
      if (cd.triangle != geometry::ClosestPoint::kNoTriangle &&
          (cd.on_mesh - cd.on_axis).norm() > 1e-9 && cd.distance < kStepLength) {
        point = cd.on_mesh;
        nrm = (cd.on_mesh - cd.on_axis).normalized();
      } else {
        const Vec3 ab = bm - am;
        const double s_ax =
            std::clamp((hit.point - am).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
        nrm = hit.point - (am + s_ax * ab);
        nrm = nrm.norm() > 1e-9 ? Vec3(nrm.normalized()) : Vec3(-hit.normal);
      }
      add(point, nrm, true);
      w.touched[li] = 1;
      finger_touched = true;
      for (int q : cl.qs) w.stopped[q] = 1;
    }
    fingers_touched += finger_touched;
  }
  // As the driver: a hand resting on its palm holds with one finger (the palm is the second).
  const bool on_palm = palm_hit.found && palm_hit.n_facets > 0;
  if (fingers_touched < (on_palm ? 1 : 2)) return PredictFail::kFingers;
  quality::QualitySettings qs;
  qs.wrench.torque_center = obj.info.center_of_mass;
  qs.wrench.torque_radius = std::max(obj.info.max_radius, 1e-6);
  const int tries = palm_contact >= 0 ? palm_hit.n_facets : 1;
  for (int k = 0; k < tries; ++k) {
    if (palm_contact >= 0) w.contacts[palm_contact].normal = -palm_hit.facets[k];
    if (!quality::is_force_closure(w.contacts, qs, w.ws)) return PredictFail::kNotFc;
  }
  return PredictFail::kNone;
}

constexpr double kDepthSlack = 0.001;        // m
constexpr double kApproachTolerance = 5e-5;  // m: the driver's contact tolerance
constexpr int kApproachSteps = 64;

}  // namespace

PredictFail predict_closing(const ObjectContext& obj, const HandModel& hand, const ClosingModel& m,
                            ClosingPrediction& w, const Vec3& start, const Vec3& X, const Vec3& Y,
                            const Vec3& Z, double friction, double& depth) {
  const double L = obj.mesh.bounds().diagonal() + 1.0;
  const double inf = std::numeric_limits<double>::infinity();
  double d_palm = inf, d_rays = inf, d_boxes = inf;
  const TcpBox* palm_box = nullptr;
  auto sweep = [&](const std::vector<TcpBox>& boxes, double& dmin, const TcpBox** which) {
    for (const auto& b : boxes) {
      const auto h =
          prism_sweep(obj, {.origin = start, .u = X, .v = Y, .w = Z, .u0 = b.lo.x(),
                            .u1 = b.hi.x(), .v0 = b.lo.y(), .v1 = b.hi.y(), .w_min = -L,
                            .w_max = L});
      if (h.found && h.w - b.hi.z() < dmin) {
        dmin = h.w - b.hi.z();
        if (which != nullptr) *which = &b;
      }
    }
  };
  sweep(m.palm_boxes, d_palm, &palm_box);
  // The finger capsules' fronts: rays along the approach (one packet).
  w.rays.resize(m.approach_points.size());
  w.ray_hits.resize(m.approach_points.size());
  for (std::size_t i = 0; i < m.approach_points.size(); ++i) {
    const Vec3& p = m.approach_points[i];
    w.rays[i].origin = start + p.x() * X + p.y() * Y - L * Z;
    w.rays[i].dir = Z;
    w.rays[i].tmin = 0;
    w.rays[i].tmax = 2 * L;
  }
  obj.rays.intersect(w.rays, w.ray_hits);
  for (std::size_t i = 0; i < m.approach_points.size(); ++i) {
    if (w.ray_hits[i].hit)
      d_rays = std::min(d_rays, w.ray_hits[i].t - L - m.approach_points[i].z());
  }
  const double d_late = std::min(d_palm, d_rays);
  if (!std::isfinite(d_late)) return PredictFail::kApproach;
  sweep(m.capsule_boxes, d_boxes, nullptr);
  const double d_early = std::min(d_palm, d_boxes);
  // Between the two: conservative advancement of the capsules (exact capsule–mesh distances,
  // as the driver's approach), from the early estimate where every capsule is still free.
  double d = d_late;
  if (d_late - d_early > kDepthSlack) {
    double at = d_early;
    for (int it = 0; it < kApproachSteps && at < d_late; ++it) {
      double gap = d_late - at;
      for (const auto& c : m.capsules) {
        const Vec3 p0 = start + c.a.x() * X + c.a.y() * Y + (c.a.z() + at) * Z;
        const Vec3 p1 = start + c.b.x() * X + c.b.y() * Y + (c.b.z() + at) * Z;
        const auto dist =
            hand::capsule_mesh_distance(p0, p1, c.r, obj.mesh, obj.bvh, gap + 1e-3, 2e-3);
        gap = std::min(gap, dist.distance);
      }
      if (gap < kApproachTolerance) break;
      at += gap - 0.5 * kApproachTolerance;
    }
    d = std::min(at, d_late);
  }
  depth = d;
  return predict_at(obj, hand, m, w, start, X, Y, Z, friction, d,
                    d_palm <= d + kApproachTolerance ? palm_box : nullptr);
}

}  // namespace pickplan::grasp::detail
