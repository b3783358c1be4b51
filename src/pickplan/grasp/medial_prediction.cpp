#include "pickplan/grasp/detail/medial_prediction.hpp"

#include <algorithm>
#include <cmath>

#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/hand/closing.hpp"

namespace pickplan::grasp::detail {

ClosingModel closing_model(const HandModel& hand, const std::string& preshape) {
  ClosingModel m;
  const auto& K = hand.kinematics;
  if (hand.palm_link < 0 || hand.closing.empty()) return m;
  if (static_cast<int>(hand.preshape(preshape).size()) != K.dof()) return m;
  std::vector<int> entries;
  const auto sem = hand.preshape_semantics.find(preshape);
  if (sem != hand.preshape_semantics.end()) entries = sem->second.close;
  if (entries.empty())
    for (std::size_t e = 0; e < hand.closing.size(); ++e) entries.push_back(static_cast<int>(e));
  for (int e : entries) {
    // Parallel jaws have their exact pre-checks (the pads' sweeps).
    if (K.joints[K.q_joints[hand.closing[e].q_index]].type == robot::JointType::kPrismatic)
      return m;
  }
  const HandShape shape = hand_shape(hand, preshape);
  double rearmost_front = 0;
  for (const auto* boxes : {&shape.palm, &shape.fingers})
    for (const auto& b : *boxes) {
      m.forward_reach = std::max(m.forward_reach, b.hi.z());
      rearmost_front = std::min(rearmost_front, b.hi.z());
    }
  m.front_span = m.forward_reach - rearmost_front;
  m.preshape = preshape;
  m.ok = true;
  return m;
}

PredictFail predict_closing(const ObjectContext& obj, const HandModel& hand, const ClosingModel& m,
                            ClosingPrediction& w, const Vec3& start, const Vec3& X, const Vec3& Y,
                            const Vec3& Z, double friction, double& depth) {
  w.contacts.clear();
  // Start with every hand box behind the object's bounding sphere (centre of mass, radius).
  const double centre = (obj.info.center_of_mass - start).dot(Z);
  const double R = obj.info.max_radius;
  const double d0 = centre - R - m.forward_reach - 1e-3;
  Pose tcp = Pose::Identity();
  tcp.linear().col(0) = X;
  tcp.linear().col(1) = Y;
  tcp.linear().col(2) = Z;
  tcp.translation() = start + d0 * Z;
  GraspEvalSettings es;
  es.closing.preshape = m.preshape;
  // Far enough for the rearmost box front (the palm) to pass the whole sphere.
  es.approach_settings.max_distance = centre + R - d0 + m.front_span;
  es.friction = friction;
  es.compute_volume = false;
  hand::ClosingResult r =
      hand::approach_and_close(hand, obj.mesh, obj.bvh, tcp, es.closing, es.approach_settings);
  if (r.collision || r.contacts.empty()) return PredictFail::kApproach;
  depth = d0 + r.approach_travel;
  if (r.status != Status::kOk) return PredictFail::kFingers;
  GraspEvaluation e = score_closing(hand, obj.info, std::move(r), es, w.ws, false);
  w.contacts = std::move(e.contacts);
  return e.quality.force_closure ? PredictFail::kNone : PredictFail::kNotFc;
}

}  // namespace pickplan::grasp::detail
