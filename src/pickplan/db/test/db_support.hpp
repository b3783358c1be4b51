#pragma once
// Helpers shared by the db tests: random grasps, a populated database, file snapshots.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "pickplan/core/rng.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/geometry/primitives.hpp"

namespace pickplan::db::testing {

inline grasp::Grasp random_grasp(Rng& rng, int candidate_index, int dof = 2) {
  grasp::Grasp g;
  g.grasp_type = candidate_index % 2 ? "precision_pinch" : "power_cylindrical";
  g.start_point = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.05;
  g.approach = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
  g.roll = rng.uniform(-M_PI, M_PI);
  g.preshape = "open";
  for (int i = 0; i < dof; ++i) {
    g.preshape_q.push_back(rng.uniform(0, 0.04));
    g.final_q.push_back(rng.uniform(0, 0.04));
  }
  const Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  g.pose = grasp::Pose::Identity();
  g.pose.linear() = q.normalized().toRotationMatrix();
  g.pose.translation() = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.1;
  const int nc = 2 + static_cast<int>(rng.uniform_int(3));
  for (int i = 0; i < nc; ++i) {
    hand::HandContact c;
    c.point = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.02;
    c.normal = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
    c.link = static_cast<int>(rng.uniform_int(4));
    c.finger = i;
    c.soft = rng.uniform() < 0.5;
    g.contacts.push_back(c);
  }
  g.quality.force_closure = rng.uniform() < 0.7;
  g.quality.epsilon = g.quality.force_closure ? rng.uniform(0, 0.3) : 0.0;
  g.quality.volume = g.quality.force_closure ? rng.uniform(0, 1e-6) : 0.0;
  g.candidate_index = candidate_index;
  return g;
}

inline ObjectRecord box_object(double size = 0.05) {
  return make_object_record(geometry::make_box(Vec3(size, size * 0.6, size * 0.4)), "box",
                            "/tmp/box.stl", "mm");
}

inline HandRecord test_hand(const std::string& name = "jaw") {
  HandRecord h;
  h.name = name;
  h.file_hash = sha256_hex(name);
  h.file_path = "/tmp/" + name + ".yaml";
  h.joint_names = {"finger_left", "finger_right"};
  return h;
}

/// Bytes and modification time of a file, to prove it was not touched.
struct FileSnapshot {
  std::string bytes;
  std::filesystem::file_time_type mtime;
  explicit FileSnapshot(const std::filesystem::path& p)
      : mtime(std::filesystem::last_write_time(p)) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    bytes = ss.str();
  }
  bool operator==(const FileSnapshot&) const = default;
};

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace pickplan::db::testing
