#pragma once
// Exact collision checking with FCL 0.7: robot link meshes as BVHModel<OBBRSS> (surfaces),
// primitives as FCL primitives (solids), the scene in a dynamic AABB tree broadphase.
// FCL stays behind a pimpl; this header does not include it.
#include <memory>
#include <span>
#include <string>

#include "pickplan/collision/checker.hpp"

namespace pickplan::collision {

struct DistanceResult {
  double distance = 0;  ///< smallest distance between a checked pair (m); 0 when touching
  std::string body_a;   ///< robot body of the closest pair
  std::string body_b;   ///< the other robot body, or "<object>/<shape index>" for the scene
};

/// Exact distance (FCL) between the shapes of two bodies placed at link poses Ta and Tb
/// (world frame): 0 when they touch. Builds the BVHs once; each call is allocation-light.
class BodyPairDistance {
 public:
  BodyPairDistance(const Body& a, const Body& b);
  ~BodyPairDistance();
  BodyPairDistance(const BodyPairDistance&) = delete;
  BodyPairDistance& operator=(const BodyPairDistance&) = delete;
  double operator()(const Pose& Ta, const Pose& Tb);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class FclChecker final : public CollisionChecker {
 public:
  /// Copies what it needs from `model` and `scene`; loads the link meshes (InputError when a
  /// mesh is missing or broken).
  FclChecker(const robot::RobotModel& model, const Scene& scene,
             const AllowedCollisionMatrix& acm = {}, const CheckerSettings& settings = {});
  /// With link bodies built once by make_robot_bodies (no mesh loading here).
  FclChecker(const robot::RobotModel& model, const RobotBodies& links, const Scene& scene,
             const CheckerSettings& settings = {});
  ~FclChecker() override;

  /// Smallest distance of the robot at q to the scene and between the self-collision pairs
  /// (each as enabled in the settings); 0 when something touches.
  DistanceResult distance(std::span<const double> q);

  /// "body touches other" for the first colliding pair at q, or empty.
  std::string describe_collision(std::span<const double> q) override;

  /// The first colliding pair at q as (body, other) names like distance(), or empty strings.
  std::pair<std::string, std::string> first_contact(std::span<const double> q);

  /// Every self-collision pair (indices into bodies().self_pairs) in contact at q,
  /// appended to `out` (cleared first). Ignores the environment.
  void colliding_self_pairs(std::span<const double> q, std::vector<int>& out);

  /// Replaces the scene (obstacles and attached objects); the robot's BVHs are kept.
  void set_scene(const Scene& scene);

  const RobotBodies& bodies() const;

  bool certifies_motions() const override { return true; }

 protected:
  bool do_in_collision(std::span<const double> q) override;
  /// Free bubbles over the exact geometry: distance() at sample states against the most any
  /// checked pair can close in between (motion_bound of each body's geometry; slow, a
  /// fallback near states the sphere model calls colliding).
  CertifyResult do_certify_motion(std::span<const double> a, std::span<const double> b,
                                  const CertifySettings& settings,
                                  MotionProver* fallback) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickplan::collision
