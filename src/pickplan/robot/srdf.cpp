// SRDF reader/writer on tinyxml2: every error names the file, the line and the element.
#include "pickplan/core/input_file.hpp"
#include "pickplan/robot/srdf.hpp"

#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <unordered_map>

#include "pickplan/core/error.hpp"

namespace pickplan::robot {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

std::string fmt(double x) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

class Parser {
 public:
  Parser(std::string_view name, const RobotModel* model, std::vector<std::string>* problems)
      : name_(name), model_(model), problems_(problems) {}

  Srdf parse(std::string_view xml) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
      throw InputError(name_ + ":" + std::to_string(doc.ErrorLineNum()) +
                       ": malformed XML: " + (doc.ErrorStr() ? doc.ErrorStr() : "?"));
    }
    const XMLElement* robot = doc.FirstChildElement("robot");
    if (robot == nullptr) throw InputError(name_ + ": no <robot> element: not an SRDF file");
    Srdf s;
    s.robot_name = attr(robot, "name", "<robot>");
    for (const XMLElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "group") {
        s.groups.push_back(group(e, s));
        group_elems_.push_back(e);
      } else if (tag == "group_state") {
        SrdfGroupState st;
        st.name = attr(e, "name", "<group_state>");
        st.group = attr(e, "group", "<group_state name='" + st.name + "'>");
        for (const XMLElement* j = e->FirstChildElement("joint"); j;
             j = j->NextSiblingElement("joint")) {
          const std::string where = "<group_state name='" + st.name + "'> <joint>";
          SrdfJointValue v;
          v.joint = attr(j, "name", where);
          v.values = numbers(j, attr(j, "value", where + " '" + v.joint + "'"),
                             where + " '" + v.joint + "'");
          st.joints.push_back(std::move(v));
        }
        s.group_states.push_back(std::move(st));
        state_elems_.push_back(e);
      } else if (tag == "end_effector") {
        SrdfEndEffector ee;
        ee.name = attr(e, "name", "<end_effector>");
        const std::string where = "<end_effector name='" + ee.name + "'>";
        ee.group = attr(e, "group", where);
        ee.parent_link = attr(e, "parent_link", where);
        if (const char* pg = e->Attribute("parent_group")) ee.parent_group = pg;
        s.end_effectors.push_back(std::move(ee));
        ee_elems_.push_back(e);
      } else if (tag == "virtual_joint") {
        SrdfVirtualJoint vj;
        vj.name = attr(e, "name", "<virtual_joint>");
        const std::string where = "<virtual_joint name='" + vj.name + "'>";
        vj.type = attr(e, "type", where);
        vj.parent_frame = attr(e, "parent_frame", where);
        vj.child_link = attr(e, "child_link", where);
        if (vj.type != "fixed" && vj.type != "floating" && vj.type != "planar") {
          fail(e, where + " has type '" + vj.type + "'; use fixed, floating or planar");
        }
        s.virtual_joints.push_back(std::move(vj));
        vj_elems_.push_back(e);
      } else if (tag == "passive_joint") {
        s.passive_joints.push_back(attr(e, "name", "<passive_joint>"));
        passive_elems_.push_back(e);
      } else if (tag == "disable_collisions") {
        DisabledCollision d;
        d.link1 = attr(e, "link1", "<disable_collisions>");
        d.link2 = attr(e, "link2", "<disable_collisions>");
        if (const char* r = e->Attribute("reason")) d.reason = r;
        s.disabled_collisions.push_back(std::move(d));
        dc_elems_.push_back(e);
      }
      // Other elements (enable_collisions, link_sphere_approximations, ...) are not kept.
    }
    check_groups(s);
    if (model_ != nullptr) validate(s);
    return s;
  }

 private:
  SrdfGroup group(const XMLElement* e, Srdf& s) {
    SrdfGroup g;
    g.name = attr(e, "name", "<group>");
    const std::string where = "<group name='" + g.name + "'>";
    for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      const std::string tag = c->Name();
      if (tag == "chain") {
        g.chains.push_back(
            {attr(c, "base_link", where + " <chain>"), attr(c, "tip_link", where + " <chain>")});
        member_elems_.push_back({c, g.name});
      } else if (tag == "joint") {
        g.joints.push_back(attr(c, "name", where + " <joint>"));
        member_elems_.push_back({c, g.name});
      } else if (tag == "link") {
        g.links.push_back(attr(c, "name", where + " <link>"));
        member_elems_.push_back({c, g.name});
      } else if (tag == "group") {
        g.subgroups.push_back(attr(c, "name", where + " <group>"));
        member_elems_.push_back({c, g.name});
      } else if (tag == "passive_joint") {
        // Some generated SRDFs put passive joints inside a group; they are robot-wide.
        s.passive_joints.push_back(attr(c, "name", where + " <passive_joint>"));
        passive_elems_.push_back(c);
      } else {
        fail(c, where + " has unknown element <" + tag +
                    ">; a group holds <chain>, <joint>, <link> and <group>");
      }
    }
    return g;
  }

  // Group names are unique and subgroups exist and form no cycle (no model needed).
  void check_groups(const Srdf& s) {
    std::unordered_map<std::string, int> index;
    for (std::size_t i = 0; i < s.groups.size(); ++i) {
      if (!index.emplace(s.groups[i].name, static_cast<int>(i)).second) {
        fail(group_elems_[i], "duplicate group '" + s.groups[i].name + "'");
      }
    }
    for (const auto& [e, owner] : member_elems_) {
      if (std::string(e->Name()) != "group") continue;
      const std::string sub = e->Attribute("name");
      if (!index.count(sub)) {
        problem(e, "group '" + owner + "' names subgroup '" + sub +
                       "', which is not defined in this SRDF");
      }
    }
    std::vector<int> state(s.groups.size(), 0);  // 0 new, 1 on the stack, 2 done
    std::function<void(int)> visit = [&](int g) {
      state[g] = 1;
      for (const auto& sub : s.groups[g].subgroups) {
        auto it = index.find(sub);
        if (it == index.end()) continue;
        if (state[it->second] == 1) {
          fail(group_elems_[g], "group '" + s.groups[g].name +
                                    "' contains itself through "
                                    "subgroup '" +
                                    sub + "'");
        }
        if (state[it->second] == 0) visit(it->second);
      }
      state[g] = 2;
    };
    for (std::size_t g = 0; g < s.groups.size(); ++g) {
      if (state[g] == 0) visit(static_cast<int>(g));
    }
  }

  void need_link(const XMLElement* e, const std::string& link, const std::string& what) {
    if (model_->find_link(link) < 0) {
      problem(e, what + " names link '" + link + "', which robot '" + model_->name +
                     "' does not have" + known_links());
    }
  }
  void need_joint(const XMLElement* e, const std::string& joint, const std::string& what) {
    if (model_->find_joint(joint) < 0) {
      problem(e, what + " names joint '" + joint + "', which robot '" + model_->name +
                     "' does not have");
    }
  }
  void need_group(const XMLElement* e, const Srdf& s, const std::string& g,
                  const std::string& what) {
    if (s.find_group(g) == nullptr) {
      problem(e, what + " names group '" + g + "', which is not defined in this SRDF");
    }
  }

  std::string known_links() const {
    std::string out = " (its links: ";
    for (std::size_t i = 0; i < model_->links.size() && i < 8; ++i) {
      out += (i ? ", " : "") + model_->links[i].name;
    }
    return out + (model_->links.size() > 8 ? ", ...)" : ")");
  }

  void validate(const Srdf& s) {
    const RobotModel& m = *model_;
    for (const auto& [e, owner] : member_elems_) {
      const std::string tag = e->Name();
      const std::string what = "group '" + owner + "' <" + tag + ">";
      if (tag == "chain") {
        const std::string base = e->Attribute("base_link"), tip = e->Attribute("tip_link");
        need_link(e, base, what);
        need_link(e, tip, what);
        const int b = m.find_link(base), t = m.find_link(tip);
        if (b >= 0 && t >= 0) {
          bool below = false;
          for (const int j : joints_to_root(m, t)) {
            if (m.joints[j].parent_link == b) {
              below = true;
              break;
            }
          }
          if (!below && t != b) {
            problem(e, what + ": tip link '" + tip + "' is not below base link '" + base +
                           "' in the kinematic tree; swap them or fix the names");
          }
        }
      } else if (tag == "joint") {
        need_joint(e, e->Attribute("name"), what);
      } else if (tag == "link") {
        need_link(e, e->Attribute("name"), what);
      }
    }
    for (std::size_t i = 0; i < s.group_states.size(); ++i) {
      const auto& st = s.group_states[i];
      const XMLElement* e = state_elems_[i];
      const std::string what = "group_state '" + st.name + "'";
      need_group(e, s, st.group, what);
      const XMLElement* je = e->FirstChildElement("joint");
      for (const auto& v : st.joints) {
        const int j = m.find_joint(v.joint);
        if (j < 0) {
          need_joint(je, v.joint, what);
        } else {
          const Joint& jt = m.joints[j];
          if (jt.type != JointType::kFixed && v.values.size() != 1) {
            problem(je, what + " gives joint '" + v.joint + "' " + std::to_string(v.values.size()) +
                            " values; it has 1 DoF");
          } else if (jt.has_position_limits && !jt.mimic && v.values.size() == 1 &&
                     (v.values[0] < jt.lower - 1e-9 || v.values[0] > jt.upper + 1e-9)) {
            problem(je, what + " sets joint '" + v.joint + "' to " + fmt(v.values[0]) +
                            ", outside its limits [" + fmt(jt.lower) + ", " + fmt(jt.upper) + "]");
          }
        }
        je = je->NextSiblingElement("joint");
      }
    }
    for (std::size_t i = 0; i < s.end_effectors.size(); ++i) {
      const auto& ee = s.end_effectors[i];
      const std::string what = "end_effector '" + ee.name + "'";
      need_group(ee_elems_[i], s, ee.group, what);
      need_link(ee_elems_[i], ee.parent_link, what);
      if (!ee.parent_group.empty()) need_group(ee_elems_[i], s, ee.parent_group, what);
    }
    for (std::size_t i = 0; i < s.virtual_joints.size(); ++i) {
      need_link(vj_elems_[i], s.virtual_joints[i].child_link,
                "virtual_joint '" + s.virtual_joints[i].name + "'");
    }
    for (std::size_t i = 0; i < s.passive_joints.size(); ++i) {
      need_joint(passive_elems_[i], s.passive_joints[i], "<passive_joint>");
    }
    for (std::size_t i = 0; i < s.disabled_collisions.size(); ++i) {
      const auto& d = s.disabled_collisions[i];
      need_link(dc_elems_[i], d.link1, "<disable_collisions>");
      need_link(dc_elems_[i], d.link2, "<disable_collisions>");
    }
  }

  [[noreturn]] void fail(const XMLElement* e, const std::string& what) const {
    throw InputError(name_ + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what);
  }
  void problem(const XMLElement* e, const std::string& what) const {
    if (problems_ == nullptr) fail(e, what);
    problems_->push_back(name_ + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what);
  }

  std::string attr(const XMLElement* e, const char* key, const std::string& where) const {
    const char* v = e->Attribute(key);
    if (v == nullptr || *v == '\0') fail(e, where + " has no '" + key + "' attribute");
    return v;
  }

  std::vector<double> numbers(const XMLElement* e, const std::string& text,
                              const std::string& where) const {
    std::istringstream in(text);
    std::vector<double> out;
    std::string tok;
    while (in >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0') {
        fail(e, where + " value='" + text + "': '" + tok + "' is not a number");
      }
      if (!std::isfinite(x)) fail(e, where + " value='" + text + "' is not finite");
      out.push_back(x);
    }
    if (out.empty()) fail(e, where + " has an empty value");
    return out;
  }

  std::string name_;
  const RobotModel* model_;
  std::vector<std::string>* problems_;
  std::vector<const XMLElement*> group_elems_, state_elems_, ee_elems_, vj_elems_, passive_elems_,
      dc_elems_;
  std::vector<std::pair<const XMLElement*, std::string>> member_elems_;
};

}  // namespace

const SrdfGroup* Srdf::find_group(std::string_view name) const {
  for (const auto& g : groups) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

const SrdfGroupState* Srdf::find_state(std::string_view name, std::string_view group) const {
  for (const auto& s : group_states) {
    if (s.name == name && (group.empty() || s.group == group)) return &s;
  }
  return nullptr;
}

Srdf parse_srdf(std::string_view xml, std::string_view name, const RobotModel* model,
                std::vector<std::string>* problems) {
  return Parser(name, model, problems).parse(xml);
}

Srdf load_srdf(const fs::path& path, const RobotModel* model, std::vector<std::string>* problems) {
  if (std::error_code ec; fs::is_directory(path, ec))
    throw InputError(path.string() + ": is a folder, not an SRDF file; give the .srdf file in it");
  const std::string xml = read_regular_file(path, "SRDF", std::uintmax_t{64} << 20);
  return parse_srdf(xml, path.string(), model, problems);
}

std::string write_srdf(const Srdf& s) {
  tinyxml2::XMLDocument doc;
  doc.InsertEndChild(doc.NewDeclaration("xml version=\"1.0\" encoding=\"utf-8\""));
  XMLElement* robot = doc.NewElement("robot");
  doc.InsertEndChild(robot);
  robot->SetAttribute("name", s.robot_name.c_str());
  auto add = [&](XMLElement* parent, const char* tag) {
    XMLElement* e = doc.NewElement(tag);
    parent->InsertEndChild(e);
    return e;
  };
  for (const auto& vj : s.virtual_joints) {
    XMLElement* e = add(robot, "virtual_joint");
    e->SetAttribute("name", vj.name.c_str());
    e->SetAttribute("type", vj.type.c_str());
    e->SetAttribute("parent_frame", vj.parent_frame.c_str());
    e->SetAttribute("child_link", vj.child_link.c_str());
  }
  for (const auto& g : s.groups) {
    XMLElement* e = add(robot, "group");
    e->SetAttribute("name", g.name.c_str());
    for (const auto& c : g.chains) {
      XMLElement* x = add(e, "chain");
      x->SetAttribute("base_link", c.base_link.c_str());
      x->SetAttribute("tip_link", c.tip_link.c_str());
    }
    for (const auto& j : g.joints) add(e, "joint")->SetAttribute("name", j.c_str());
    for (const auto& l : g.links) add(e, "link")->SetAttribute("name", l.c_str());
    for (const auto& sg : g.subgroups) add(e, "group")->SetAttribute("name", sg.c_str());
  }
  for (const auto& st : s.group_states) {
    XMLElement* e = add(robot, "group_state");
    e->SetAttribute("name", st.name.c_str());
    e->SetAttribute("group", st.group.c_str());
    for (const auto& v : st.joints) {
      XMLElement* x = add(e, "joint");
      x->SetAttribute("name", v.joint.c_str());
      std::string text;
      for (std::size_t i = 0; i < v.values.size(); ++i) text += (i ? " " : "") + fmt(v.values[i]);
      x->SetAttribute("value", text.c_str());
    }
  }
  for (const auto& ee : s.end_effectors) {
    XMLElement* e = add(robot, "end_effector");
    e->SetAttribute("name", ee.name.c_str());
    e->SetAttribute("parent_link", ee.parent_link.c_str());
    e->SetAttribute("group", ee.group.c_str());
    if (!ee.parent_group.empty()) e->SetAttribute("parent_group", ee.parent_group.c_str());
  }
  for (const auto& p : s.passive_joints)
    add(robot, "passive_joint")->SetAttribute("name", p.c_str());
  for (const auto& d : s.disabled_collisions) {
    XMLElement* e = add(robot, "disable_collisions");
    e->SetAttribute("link1", d.link1.c_str());
    e->SetAttribute("link2", d.link2.c_str());
    if (!d.reason.empty()) e->SetAttribute("reason", d.reason.c_str());
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

void save_srdf(const Srdf& srdf, const fs::path& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path.string() + ": cannot write (does the folder exist?)");
  out << write_srdf(srdf);
  if (!out) throw InputError(path.string() + ": write failed (disk full?)");
}

std::vector<int> group_joints(const Srdf& srdf, const RobotModel& model, std::string_view group) {
  std::vector<char> in(model.joints.size(), 0);
  std::vector<std::string> stack = {std::string(group)};
  std::vector<std::string> seen;
  auto unknown = [&](const std::string& kind, const std::string& n) {
    throw InputError("group '" + std::string(group) + "': unknown " + kind + " '" + n +
                     "' in robot '" + model.name + "'");
  };
  while (!stack.empty()) {
    const std::string gname = stack.back();
    stack.pop_back();
    if (std::find(seen.begin(), seen.end(), gname) != seen.end()) continue;
    seen.push_back(gname);
    const SrdfGroup* g = srdf.find_group(gname);
    if (g == nullptr) {
      throw InputError("no group '" + gname + "' in the SRDF of robot '" + srdf.robot_name + "'");
    }
    for (const auto& c : g->chains) {
      const int b = model.find_link(c.base_link), t = model.find_link(c.tip_link);
      if (b < 0) unknown("link", c.base_link);
      if (t < 0) unknown("link", c.tip_link);
      if (t != b) {
        for (const int j : joints_to_root(model, t)) {
          in[j] = 1;
          if (model.joints[j].parent_link == b) break;
        }
      }
    }
    for (const auto& jn : g->joints) {
      const int j = model.find_joint(jn);
      if (j < 0) unknown("joint", jn);
      in[j] = 1;
    }
    for (const auto& ln : g->links) {
      const int l = model.find_link(ln);
      if (l < 0) unknown("link", ln);
      if (model.links[l].parent_joint >= 0) in[model.links[l].parent_joint] = 1;
    }
    for (const auto& sg : g->subgroups) stack.push_back(sg);
  }
  std::vector<int> out;
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    if (in[j] && model.joints[j].type != JointType::kFixed) out.push_back(static_cast<int>(j));
  }
  return out;
}

int group_tip_link(const Srdf& srdf, const RobotModel& model, std::string_view group) {
  const SrdfGroup* g = srdf.find_group(group);
  if (g == nullptr) {
    throw InputError("no group '" + std::string(group) + "' in the SRDF of robot '" +
                     srdf.robot_name + "'");
  }
  if (!g->chains.empty()) {
    const int t = model.find_link(g->chains.back().tip_link);
    if (t < 0) {
      throw InputError("group '" + g->name + "': unknown tip link '" + g->chains.back().tip_link +
                       "'");
    }
    return t;
  }
  const auto js = group_joints(srdf, model, group);
  if (js.empty()) {
    throw InputError("group '" + g->name + "' has no moving joints: it has no tip link");
  }
  return model.joints[js.back()].child_link;  // topological order: the last one is deepest
}

std::vector<double> state_configuration(const Srdf& srdf, const RobotModel& model,
                                        std::string_view state, std::span<const double> base) {
  const SrdfGroupState* st = srdf.find_state(state);
  if (st == nullptr) {
    std::string known;
    for (const auto& s : srdf.group_states) known += (known.empty() ? "" : ", ") + s.name;
    throw InputError("no named state '" + std::string(state) + "' in the SRDF of robot '" +
                     srdf.robot_name + "' (it has: " + (known.empty() ? "none" : known) + ")");
  }
  if (static_cast<int>(base.size()) != model.dof()) {
    throw InputError("state_configuration: base has " + std::to_string(base.size()) +
                     " values, the robot " + std::to_string(model.dof()) + " joints");
  }
  std::vector<double> q(base.begin(), base.end());
  for (const auto& v : st->joints) {
    const int j = model.find_joint(v.joint);
    if (j < 0) {
      throw InputError("named state '" + st->name + "' sets unknown joint '" + v.joint + "'");
    }
    if (model.joints[j].q_index >= 0 && !v.values.empty()) q[model.joints[j].q_index] = v.values[0];
  }
  return q;
}

}  // namespace pickplan::robot
