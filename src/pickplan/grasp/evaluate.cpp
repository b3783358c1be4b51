#include "pickplan/grasp/evaluate.hpp"

#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::grasp {

ObjectFrameInfo object_frame_info(const geometry::TriangleMesh& mesh) {
  return object_frame_info(mesh, geometry::validate_mesh(mesh).solid);
}

ObjectFrameInfo object_frame_info(const geometry::TriangleMesh& mesh, bool solid) {
  ObjectFrameInfo info;
  if (solid) {
    info.center_of_mass = geometry::compute_mass_properties(mesh).center_of_mass;
    info.com_exact = true;
  } else {
    info.center_of_mass = mesh.bounds().center();
  }
  for (const auto& v : mesh.vertices()) {
    if (v.allFinite())
      info.max_radius = std::max(info.max_radius, (v - info.center_of_mass).norm());
  }
  if (!(info.max_radius > 0)) info.max_radius = 1.0;
  return info;
}

GraspEvaluation score_closing(const hand::HandModel& hand, const ObjectFrameInfo& info,
                              hand::ClosingResult closing, const GraspEvalSettings& s,
                              quality::QualityWorkspace& ws, bool epsilon) {
  GraspEvaluation e;
  e.closing = std::move(closing);
  const double mu = s.friction.value_or(hand.friction);
  const double gamma = s.torsional_friction.value_or(hand.torsional_friction);
  for (const auto& c : e.closing.contacts) {
    quality::Contact q;
    q.point = c.point;
    q.normal = c.normal;
    q.friction = mu;
    if (c.soft && hand.contact == hand::ContactKind::kSoftFinger) {
      q.model = quality::ContactModel::kSoftFinger;
      q.torsional_friction = gamma;
    }
    e.contacts.push_back(q);
  }
  quality::QualitySettings qs;
  qs.norm = s.norm;
  qs.wrench.cone_edges = s.cone_edges;
  qs.wrench.torque_center = info.center_of_mass;
  qs.wrench.torque_radius = info.max_radius;
  if (epsilon) {
    e.quality = quality::evaluate_epsilon(e.contacts, qs, ws);
  } else {
    e.quality.force_closure = quality::is_force_closure(e.contacts, qs, ws);
  }
  if (epsilon && s.compute_volume && e.quality.force_closure) {
    e.volume = quality::wrench_space_volume(e.contacts, qs.wrench);
  }
  e.valid = !e.closing.collision && e.closing.status == Status::kOk && e.quality.force_closure;
  return e;
}

GraspEvaluation evaluate_grasp(const hand::HandModel& hand, const geometry::TriangleMesh& object,
                               const geometry::MeshBvh& bvh, const ObjectFrameInfo& info,
                               const hand::Pose& tcp_in_object, const GraspEvalSettings& s,
                               quality::QualityWorkspace& ws) {
  return score_closing(hand, info,
                       s.approach ? hand::approach_and_close(hand, object, bvh, tcp_in_object,
                                                             s.closing, s.approach_settings)
                                  : hand::close_hand(hand, object, bvh, tcp_in_object, s.closing),
                       s, ws, true);
}

}  // namespace pickplan::grasp
