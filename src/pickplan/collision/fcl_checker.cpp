#include "pickplan/collision/fcl_checker.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "pickplan/collision/detail/bisection.hpp"
#include "pickplan/collision/sphere_model.hpp"
#include "pickplan/core/error.hpp"

namespace pickplan::collision {

namespace {

using Geom = std::shared_ptr<fcl::CollisionGeometryd>;

Geom make_geometry(const Shape& s, std::map<const geometry::TriangleMesh*, Geom>& mesh_cache) {
  switch (s.kind) {
    case Shape::Kind::kBox:
      return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case Shape::Kind::kCylinder:
      return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
    case Shape::Kind::kCapsule:
      return std::make_shared<fcl::Capsuled>(s.radius, s.length);
    case Shape::Kind::kSphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case Shape::Kind::kMesh: {
      Geom& g = mesh_cache[s.mesh.get()];
      if (!g) {
        auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
        std::vector<fcl::Vector3d> v(s.mesh->vertices().begin(), s.mesh->vertices().end());
        std::vector<fcl::Triangle> t;
        t.reserve(s.mesh->num_triangles());
        for (const auto& tri : s.mesh->triangles()) t.emplace_back(tri[0], tri[1], tri[2]);
        bvh->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
        bvh->addSubModel(v, t);
        bvh->endModel();
        bvh->computeLocalAABB();
        g = bvh;
      }
      return g;
    }
  }
  return nullptr;
}

struct CollideData {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  bool done = false;
  const fcl::CollisionObjectd* hit = nullptr;
  const fcl::CollisionObjectd* hit2 = nullptr;
};

bool collide_callback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* p) {
  auto* d = static_cast<CollideData*>(p);
  if (d->done) return true;
  d->result.clear();
  fcl::collide(a, b, d->request, d->result);
  if (d->result.isCollision()) {
    d->done = true;
    d->hit = a;
    d->hit2 = b;
  }
  return d->done;
}

}  // namespace

struct BodyPairDistance::Impl {
  std::map<const geometry::TriangleMesh*, Geom> cache;
  std::vector<std::pair<Geom, Pose>> a, b;
};

BodyPairDistance::BodyPairDistance(const Body& a, const Body& b) : impl_(std::make_unique<Impl>()) {
  for (const Shape& s : a.shapes) impl_->a.emplace_back(make_geometry(s, impl_->cache), s.pose);
  for (const Shape& s : b.shapes) impl_->b.emplace_back(make_geometry(s, impl_->cache), s.pose);
}

BodyPairDistance::~BodyPairDistance() = default;

double BodyPairDistance::operator()(const Pose& Ta, const Pose& Tb) {
  double best = std::numeric_limits<double>::infinity();
  fcl::DistanceRequestd request;
  for (const auto& [ga, pa] : impl_->a)
    for (const auto& [gb, pb] : impl_->b) {
      fcl::DistanceResultd result;
      fcl::distance(ga.get(), fcl::Transform3d((Ta * pa).matrix()), gb.get(),
                    fcl::Transform3d((Tb * pb).matrix()), request, result);
      best = std::min(best, std::max(0.0, result.min_distance));
      if (best <= 0) return 0;
    }
  return best;
}

struct FclChecker::Impl {
  robot::RobotModel model;
  robot::RobotData data;
  CheckerSettings settings;
  RobotBodies rb;
  std::vector<std::vector<std::unique_ptr<fcl::CollisionObjectd>>> body_objects;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> env_objects;
  std::vector<std::string> env_names;  // parallel to env_objects
  std::map<const fcl::CollisionObjectd*, std::size_t> env_index;
  fcl::DynamicAABBTreeCollisionManagerd env;

  RobotBodies links;
  std::map<const geometry::TriangleMesh*, Geom> cache;  // BVHs, kept across set_scene

  Impl(const robot::RobotModel& m, const RobotBodies& l, const Scene& scene,
       const CheckerSettings& s)
      : model(m), data(model), settings(s), links(l) {
    set_scene(scene);
  }

  // Scenes are checked at once and built on the first query that needs them: a planner
  // whose fast checker decides everything never pays for the FCL objects.
  void set_scene(const Scene& scene) {
    for (std::size_t o = 0; o < scene.objects.size(); ++o)
      for (std::size_t k = 0; k < scene.objects[o].shapes.size(); ++k)
        validate(scene.objects[o].shapes[k],
                 "scene object '" + scene.objects[o].name + "' shape " + std::to_string(k));
    RobotBodies next = add_attached_bodies(links, model, scene);  // throws on bad attachments
    const bool robot_changes = !built || attached_before || !scene.attached.empty();
    if (robot_changes) rb = std::move(next), bounds_stale = true;
    pending = scene;
    rebuild_bodies = rebuild_bodies || robot_changes;
    attached_before = !scene.attached.empty();
    built = true;
  }
  void ensure() {
    if (!pending) return;
    if (rebuild_bodies) {
      body_objects.clear();
      for (const Body& b : rb.bodies) {
        auto& objs = body_objects.emplace_back();
        for (const Shape& sh : b.shapes)
          objs.push_back(std::make_unique<fcl::CollisionObjectd>(make_geometry(sh, cache)));
      }
      rebuild_bodies = false;
    }
    const Scene& scene = *pending;
    env.clear();
    env_objects.clear();
    env_names.clear();
    env_index.clear();
    std::vector<fcl::CollisionObjectd*> raw;
    for (std::size_t o = 0; o < scene.objects.size(); ++o)
      for (std::size_t k = 0; k < scene.objects[o].shapes.size(); ++k) {
        const Shape& sh = scene.objects[o].shapes[k];
        auto obj = std::make_unique<fcl::CollisionObjectd>(make_geometry(sh, cache),
                                                           fcl::Transform3d(sh.pose.matrix()));
        obj->computeAABB();
        env_index[obj.get()] = env_objects.size();
        raw.push_back(obj.get());
        env_objects.push_back(std::move(obj));
        env_names.push_back(scene.objects[o].name + "/" + std::to_string(k));
      }
    if (!raw.empty()) env.registerObjects(raw);
    env.setup();
    pending.reset();
  }
  std::optional<Scene> pending;
  bool built = false, attached_before = false, rebuild_bodies = false;

  // Certification: per body the motion bound of its geometry against the world, per self pair
  // the two bodies' relative one (rebuilt with the bodies).
  std::vector<MotionBound> env_bounds, pair_bounds;
  bool bounds_stale = true;
  detail::Bisection bisection;

  static double shape_reach(const Shape& sh) {
    const double t = sh.pose.translation().norm();
    switch (sh.kind) {
      case Shape::Kind::kBox:
        return t + 0.5 * sh.size.norm();
      case Shape::Kind::kCylinder:
        return t + std::hypot(sh.radius, 0.5 * sh.length);
      case Shape::Kind::kCapsule:
        return t + sh.radius + 0.5 * sh.length;
      case Shape::Kind::kSphere:
        return t + sh.radius;
      case Shape::Kind::kMesh: {
        double r = 0;
        for (const Vec3& v : sh.mesh->vertices()) r = std::max(r, (sh.pose * v).norm());
        return r;
      }
    }
    return std::numeric_limits<double>::infinity();
  }
  void ensure_bounds() {
    if (!bounds_stale) return;
    std::vector<double> reach;
    env_bounds.clear();
    pair_bounds.clear();
    for (const Body& b : rb.bodies) {
      double r = 0;
      for (const Shape& sh : b.shapes) r = std::max(r, shape_reach(sh));
      reach.push_back(r * (1 + 1e-9) + 1e-9);
      env_bounds.push_back(motion_bound(model, b.link, reach.back()));
    }
    for (const auto& [a, b] : rb.self_pairs)
      pair_bounds.push_back(motion_bound(model, rb.bodies[a].link, reach[a], rb.bodies[b].link, reach[b]));
    bounds_stale = false;
  }

  void update(std::span<const double> q) {
    ensure();
    robot::forward_kinematics(model, data, q);
    for (std::size_t b = 0; b < rb.bodies.size(); ++b) {
      const Pose& T = data.link_poses[rb.bodies[b].link];
      for (std::size_t k = 0; k < body_objects[b].size(); ++k) {
        const Pose P = T * rb.bodies[b].shapes[k].pose;
        body_objects[b][k]->setTransform(fcl::Transform3d(P.matrix()));
        body_objects[b][k]->computeAABB();
      }
    }
  }

  // Smallest distance over the pairs asked for (environment, self pairs), 0 when touching.
  DistanceResult distance(std::span<const double> q, bool environment, bool self_collision) {
    update(q);
    DistanceResult best;
    best.distance = std::numeric_limits<double>::infinity();
    fcl::DistanceRequestd req;
    fcl::DistanceResultd res;
    auto consider = [&](fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, const std::string& na,
                        const std::string& nb) {
      // The boxes' distance is a lower bound of the objects': a pair whose boxes are no nearer
      // than the best so far cannot be nearer either.
      if (a->getAABB().distance(b->getAABB()) >= best.distance) return;
      res.clear();
      double d = fcl::distance(a, b, req, res);
      if (d < 0) d = 0;  // FCL reports -1 for overlapping objects
      if (d < best.distance) {
        best.distance = d;
        best.body_a = na;
        best.body_b = nb;
      }
    };
    if (environment)
      for (std::size_t b = 0; b < rb.bodies.size(); ++b)
        for (auto& o : body_objects[b])
          for (std::size_t e = 0; e < env_objects.size(); ++e)
            consider(o.get(), env_objects[e].get(), rb.bodies[b].name, env_names[e]);
    if (self_collision)
      for (const auto& [a, b] : rb.self_pairs)
        for (auto& oa : body_objects[a])
          for (auto& ob : body_objects[b])
            consider(oa.get(), ob.get(), rb.bodies[a].name, rb.bodies[b].name);
    // Distance queries between meshes report > 0 for some touching pairs; trust collide().
    if (best.distance > 0 && !first_contact().first.empty()) best.distance = 0;
    return best;
  }

  // After update(): first colliding (body, other) names, or empty.
  std::pair<std::string, std::string> first_contact() {
    if (settings.environment && !env_objects.empty()) {
      for (std::size_t b = 0; b < rb.bodies.size(); ++b)
        for (auto& obj : body_objects[b]) {
          CollideData d;
          env.collide(obj.get(), &d, collide_callback);
          if (d.done) {
            // The callback's argument order is not specified; name the scene side.
            auto it = env_index.find(d.hit);
            if (it == env_index.end()) it = env_index.find(d.hit2);
            return {rb.bodies[b].name, it != env_index.end() ? env_names[it->second] : "scene"};
          }
        }
    }
    if (settings.self_collision) {
      fcl::CollisionRequestd req;
      fcl::CollisionResultd res;
      for (const auto& [a, b] : rb.self_pairs)
        for (auto& oa : body_objects[a])
          for (auto& ob : body_objects[b]) {
            if (!oa->getAABB().overlap(ob->getAABB())) continue;
            res.clear();
            if (fcl::collide(oa.get(), ob.get(), req, res) > 0)
              return {rb.bodies[a].name, rb.bodies[b].name};
          }
    }
    return {};
  }
};

FclChecker::FclChecker(const robot::RobotModel& model, const Scene& scene,
                       const AllowedCollisionMatrix& acm, const CheckerSettings& settings)
    : CollisionChecker(model.dof()),
      impl_(std::make_unique<Impl>(model, make_robot_bodies(model, acm), scene, settings)) {}

FclChecker::FclChecker(const robot::RobotModel& model, const RobotBodies& links, const Scene& scene,
                       const CheckerSettings& settings)
    : CollisionChecker(model.dof()), impl_(std::make_unique<Impl>(model, links, scene, settings)) {}

FclChecker::~FclChecker() = default;

const RobotBodies& FclChecker::bodies() const { return impl_->rb; }

void FclChecker::set_scene(const Scene& scene) { impl_->set_scene(scene); }

void FclChecker::colliding_self_pairs(std::span<const double> q, std::vector<int>& out) {
  if (q.size() != static_cast<std::size_t>(dof()))
    throw InputError("colliding_self_pairs: wrong number of joint values");
  Impl& I = *impl_;
  I.update(q);
  out.clear();
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  for (std::size_t p = 0; p < I.rb.self_pairs.size(); ++p) {
    const auto [a, b] = I.rb.self_pairs[p];
    bool hit = false;
    for (auto& oa : I.body_objects[a]) {
      for (auto& ob : I.body_objects[b]) {
        if (!oa->getAABB().overlap(ob->getAABB())) continue;
        res.clear();
        if (fcl::collide(oa.get(), ob.get(), req, res) > 0) {
          hit = true;
          break;
        }
      }
      if (hit) break;
    }
    if (hit) out.push_back(static_cast<int>(p));
  }
}

bool FclChecker::do_in_collision(std::span<const double> q) {
  impl_->update(q);
  return !impl_->first_contact().first.empty();
}

std::pair<std::string, std::string> FclChecker::first_contact(std::span<const double> q) {
  if (q.size() != static_cast<std::size_t>(dof()))
    throw InputError("first_contact: wrong number of joint values");
  impl_->update(q);
  return impl_->first_contact();
}

std::string FclChecker::describe_collision(std::span<const double> q) {
  const auto [a, b] = first_contact(q);
  return a.empty() ? std::string() : a + " touches " + b;
}

CertifyResult FclChecker::do_certify_motion(std::span<const double> a, std::span<const double> b,
                                            const CertifySettings& settings,
                                            MotionProver* fallback) {
  Impl& I = *impl_;
  I.ensure();
  I.ensure_bounds();
  auto along = [&](const MotionBound& mb) {
    double x = 0;
    for (std::size_t i = 0; i < mb.q.size(); ++i) {
      const double dq = std::abs(b[mb.q[i]] - a[mb.q[i]]);
      if (dq > 0) x += mb.coef[i] * dq;
    }
    return x;
  };
  // One term: the smallest distance over every checked pair, which shrinks no faster than the
  // pair that closes in fastest.
  const bool env = settings.environment && I.settings.environment;
  const bool self = settings.self_collision && I.settings.self_collision;
  double bound = 0;
  if (env && !I.env_objects.empty())
    for (const MotionBound& mb : I.env_bounds) bound = std::max(bound, along(mb));
  if (self)
    for (const MotionBound& mb : I.pair_bounds) bound = std::max(bound, along(mb));
  const std::size_t n = static_cast<std::size_t>(dof());
  return I.bisection.run(
      a, b, 1, &bound, nullptr, settings,
      [&](const double* qs, int m, const float*, const std::uint8_t*, float* out) {
        for (int i = 0; i < m; ++i) {
          // FCL's distances hold to about its GJK tolerance: 1 µm less, rounded down to float.
          const double d = I.distance(std::span<const double>(qs + i * n, n), env, self).distance -
                           1e-6;
          out[i] = std::nextafter(static_cast<float>(d), -std::numeric_limits<float>::infinity());
        }
      },
      [&](std::span<const double> u, std::span<const double> v, const std::uint8_t*) {
        CertifySettings scope = settings;
        scope.environment = env, scope.self_collision = self;
        return fallback && fallback->prove(u, v, scope);
      });
}

DistanceResult FclChecker::distance(std::span<const double> q) {
  if (q.size() != static_cast<std::size_t>(dof()))
    throw InputError("distance: got " + std::to_string(q.size()) + " joint values, the robot has " +
                     std::to_string(dof()));
  return impl_->distance(q, impl_->settings.environment, impl_->settings.self_collision);
}

}  // namespace pickplan::collision
