#include "pickplan/db/graspit.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "pickplan/core/error.hpp"

namespace pickplan::db {

namespace {

std::string full_transform(const Eigen::Isometry3d& p) {
  Eigen::Quaterniond q(p.linear());
  if (q.w() < 0) q.coeffs() *= -1;
  const Eigen::Vector3d t = p.translation() * 1000.0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "(%.17g %.17g %.17g %.17g)[%.17g %.17g %.17g]", q.w(), q.x(),
                q.y(), q.z(), t.x(), t.y(), t.z());
  return buf;
}

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      default: out += c;
    }
  }
  return out;
}

Eigen::Isometry3d parse_transform(const tinyxml2::XMLElement* parent, const std::string& where) {
  const auto* t = parent->FirstChildElement("transform");
  if (t == nullptr) return Eigen::Isometry3d::Identity();
  const auto* f = t->FirstChildElement("fullTransform");
  if (f == nullptr || f->GetText() == nullptr) {
    throw InputError(where + ": <transform> without <fullTransform>(qw qx qy qz)[x y z]"
                             "</fullTransform> (the only transform form read)");
  }
  double v[7];
  char open1, close1, open2, close2;
  std::istringstream in(f->GetText());
  in >> open1 >> v[0] >> v[1] >> v[2] >> v[3] >> close1 >> open2 >> v[4] >> v[5] >> v[6] >> close2;
  if (!in || open1 != '(' || close1 != ')' || open2 != '[' || close2 != ']') {
    throw InputError(where + ": fullTransform '" + std::string(f->GetText()) +
                     "': expected (qw qx qy qz)[x y z] (mm)");
  }
  for (const double x : v) {
    if (!std::isfinite(x)) throw InputError(where + ": fullTransform has a value that is not finite");
  }
  const Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
  if (std::abs(q.norm() - 1) > 1e-6) {
    throw InputError(where + ": fullTransform's quaternion is not unit (norm " +
                     std::to_string(q.norm()) + ")");
  }
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = Eigen::Vector3d(v[4], v[5], v[6]) / 1000.0;
  return p;
}

std::string text_of(const tinyxml2::XMLElement* parent, const char* name, const std::string& where) {
  const auto* e = parent->FirstChildElement(name);
  if (e == nullptr || e->GetText() == nullptr) {
    throw InputError(where + ": <" + parent->Name() + "> has no <" + name + ">");
  }
  return e->GetText();
}

}  // namespace

std::string write_graspit_world(const GraspitWorld& w) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<world>\n  <graspableBody>\n    <filename>"
    << escape(w.object_file) << "</filename>\n    <transform>\n      <fullTransform>"
    << full_transform(w.object_pose) << "</fullTransform>\n    </transform>\n  </graspableBody>\n"
    << "  <robot>\n    <filename>" << escape(w.robot_file) << "</filename>\n    <dofValues>";
  char buf[32];
  for (const double q : w.dof_values) {
    std::snprintf(buf, sizeof buf, "%.17g ", q);
    x << buf;
  }
  x << "</dofValues>\n    <transform>\n      <fullTransform>" << full_transform(w.robot_pose)
    << "</fullTransform>\n    </transform>\n  </robot>\n</world>\n";
  return x.str();
}

GraspitWorld parse_graspit_world(const std::string& xml, const std::string& where) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw InputError(where + ": not XML (" + std::string(doc.ErrorStr()) + ")");
  }
  const auto* world = doc.FirstChildElement("world");
  if (world == nullptr) throw InputError(where + ": no <world> element; not a GraspIt! world file");
  const auto* body = world->FirstChildElement("graspableBody");
  const auto* robot = world->FirstChildElement("robot");
  if (body == nullptr || robot == nullptr) {
    throw InputError(where + ": a GraspIt! world here needs a <graspableBody> and a <robot>");
  }
  GraspitWorld w;
  w.object_file = text_of(body, "filename", where);
  w.object_pose = parse_transform(body, where + " graspableBody");
  w.robot_file = text_of(robot, "filename", where);
  w.robot_pose = parse_transform(robot, where + " robot");
  if (const auto* d = robot->FirstChildElement("dofValues"); d != nullptr && d->GetText() != nullptr) {
    std::istringstream in(d->GetText());
    std::string tok;
    while (in >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0' || !std::isfinite(v)) {
        throw InputError(where + ": dofValues '" + tok + "' is not a number");
      }
      w.dof_values.push_back(v);
    }
  }
  return w;
}

}  // namespace pickplan::db
