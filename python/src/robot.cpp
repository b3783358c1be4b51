// Robots: URDF (+ SRDF) with the generated sphere model; forward kinematics, Jacobians, and
// collision checks of one configuration or an (n, dof) batch against a MoveIt planning scene.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <chrono>
#include <limits>
#include <map>
#include <memory>
#include <optional>

#include "bindings.hpp"
#include "pickplan/collision/acm.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/robot/analytic_ik.hpp"
#include "pickplan/robot/check.hpp"
#include "pickplan/robot/ik.hpp"

namespace pickplan::python {
namespace {

Eigen::Matrix4d matrix_of(const robot::Pose& p) { return p.matrix(); }

int link_index(const Robot& rb, const std::string& link) {
  const int i = rb.model().find_link(link);
  if (i < 0) throw py::value_error("link '" + link + "': not a link of robot '" + rb.model().name + "'");
  return i;
}

/// One checker over a robot and a scene; `kind` spheres (fast, conservative by the sphere
/// cover) or fcl (exact meshes).
class Checker {
 public:
  Checker(const Robot& rb, const std::optional<std::string>& scene, const std::string& kind)
      : robot_(rb) {
    if (scene) scene_ = collision::load_planning_scene(*scene);
    if (kind == "spheres") {
      checker_ = std::make_unique<collision::SphereChecker>(rb.model(), rb.r->spheres, scene_,
                                                             rb.r->acm);
    } else if (kind == "fcl") {
      checker_ = std::make_unique<collision::FclChecker>(rb.model(), rb.r->links, scene_);
    } else {
      throw py::value_error("kind '" + kind + "': use 'spheres' or 'fcl'");
    }
  }
  int dof() const { return checker_->dof(); }
  bool in_collision(const py::handle& q) {
    const auto v = configuration(robot_, q);
    return checker_->in_collision(v);
  }
  py::array_t<bool> in_collision_batch(const py::handle& qs) {
    const auto a = as_matrix(qs, dof(), "qs");
    const auto n = static_cast<std::size_t>(a.shape(0));
    py::array_t<bool> out(static_cast<py::ssize_t>(n));
    static_assert(sizeof(bool) == sizeof(std::uint8_t));
    {
      py::gil_scoped_release free;
      checker_->in_collision_batch(
          std::span<const double>(a.data(), n * static_cast<std::size_t>(dof())),
          std::span<std::uint8_t>(reinterpret_cast<std::uint8_t*>(out.mutable_data()), n));
    }
    return out;
  }
  /// The same batch check timed inside C++ (`repeats` times, best run): the baseline the
  /// overhead bench compares the Python calls with.
  double native_batch_seconds(const py::handle& qs, int repeats) {
    const auto a = as_matrix(qs, dof(), "qs");
    const auto n = static_cast<std::size_t>(a.shape(0));
    std::vector<std::uint8_t> out(n);
    const std::span<const double> in(a.data(), n * static_cast<std::size_t>(dof()));
    double best = 1e300;
    py::gil_scoped_release free;
    for (int k = 0; k < repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      checker_->in_collision_batch(in, out);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  }
  /// One configuration after another, each checked alone, timed inside C++ (best of
  /// `repeats`): seconds per configuration.
  double native_single_seconds(const py::handle& qs, int repeats) {
    const auto a = as_matrix(qs, dof(), "qs");
    const auto n = static_cast<std::size_t>(a.shape(0));
    const auto d = static_cast<std::size_t>(dof());
    double best = 1e300;
    py::gil_scoped_release free;
    for (int k = 0; k < repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t i = 0; i < n; ++i)
        (void)checker_->in_collision(std::span<const double>(a.data() + i * d, d));
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best / static_cast<double>(n);
  }

 private:
  Robot robot_;
  collision::Scene scene_;
  std::unique_ptr<collision::CollisionChecker> checker_;
};

/// IK of `link` (with `tip_offset`) at `target`: the closed form where the chain has the
/// structure (method "auto" or "analytic"), numeric otherwise.
py::dict inverse_kinematics(const Robot& r, const Eigen::Matrix4d& target, const std::string& link,
                            const py::object& seed, const Eigen::Matrix4d& tip_offset,
                            const std::string& method, int max_solutions, double timeout_s,
                            std::uint64_t random_seed) {
  if (method != "auto" && method != "analytic" && method != "numeric")
    throw py::value_error("method '" + method + "': use 'auto', 'analytic' or 'numeric'");
  if (max_solutions < 1) throw py::value_error("max_solutions: give at least 1");
  const auto& model = r.model();
  const int tip = link_index(r, link);
  const robot::Pose goal = rigid_pose(target, "target"), offset = rigid_pose(tip_offset, "tip_offset");
  std::vector<double> q0 = seed.is_none() ? std::vector<double>(model.dof(), 0.0)
                                          : configuration(r, seed);
  py::dict out;
  py::list solutions;
  std::string why;
  std::optional<robot::AnalyticIk> closed;
  if (method != "numeric") closed = robot::AnalyticIk::make(model, tip, offset, &why);
  if (method == "analytic" && !closed)
    throw py::value_error("method 'analytic': the chain to '" + link + "' has no closed form (" +
                          why + "); use method='numeric'");
  const auto t0 = std::chrono::steady_clock::now();
  if (closed) {
    std::vector<double> buf(robot::AnalyticIk::kMaxSolutions * model.dof());
    const int n = closed->solve(goal, q0, buf);
    for (int k = 0; k < std::min(n, max_solutions); ++k)
      solutions.append(py::array_t<double>(model.dof(), buf.data() + k * model.dof()));
    out["method"] = "analytic";
    out["status"] = n > 0 ? "ok" : "no_result";
  } else {
    robot::IkSettings s;
    s.max_solutions = max_solutions;
    s.timeout_s = timeout_s;
    s.seed = random_seed;
    robot::RobotData data(model);
    robot::IkResult res;
    {
      py::gil_scoped_release free;
      res = robot::solve_ik(model, data, tip, goal, q0, s, offset);
    }
    for (const auto& sol : res.solutions) solutions.append(py::array_t<double>(sol.q.size(), sol.q.data()));
    out["method"] = "numeric";
    out["status"] = std::string(to_string(res.status));
    out["seed"] = res.seed;
  }
  out["solutions"] = solutions;
  out["time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

std::vector<double> configuration(const Robot& rb, const py::handle& q) {
  const auto a = as_matrix(q, 0, "q");
  if (a.ndim() != 1 || a.shape(0) != rb.model().dof())
    throw py::value_error("q: expected " + std::to_string(rb.model().dof()) +
                          " joint values (the robot's dof, in joint_names order)");
  return {a.data(), a.data() + a.shape(0)};
}

void add_robot(py::module_& m) {
  m.def(
      "check_robot",
      [](const std::string& urdf, const std::optional<std::string>& srdf,
         const std::map<std::string, std::string>& packages) {
        robot::UrdfLoadSettings ls;
        for (const auto& [name, dir] : packages) ls.packages[name] = dir;
        ls.package_path = robot::ros_package_path();
        std::string text;
        {
          py::gil_scoped_release free;
          text = robot::check_robot(urdf, srdf.value_or(""), ls).json;
        }
        return py::module_::import("json").attr("loads")(text);
      },
      py::arg("urdf"), py::arg("srdf") = py::none(),
      py::arg("packages") = std::map<std::string, std::string>{},
      "`pickplan robot check`: what is wrong with a URDF (and its SRDF): the CLI's JSON keys "
      "(robot, dof, links, joints, root, frames, missing_meshes, unreadable_meshes, issues, "
      "warnings, srdf). packages: {'name': 'dir'} for package:// URIs.\n\n"
      ">>> pickplan.check_robot('data/robots/panda/panda.urdf')['issues']");
  py::class_<Robot>(m, "Robot", "A robot from a URDF (+ SRDF), with its generated sphere model.")
      .def(py::init([](const std::string& urdf, const std::optional<std::string>& srdf) {
             py::gil_scoped_release free;
             return Robot{std::make_shared<const motion::PlanningRobot>(
                 motion::load_planning_robot(urdf, srdf.value_or("")))};
           }),
           py::arg("urdf"), py::arg("srdf") = py::none(),
           "Loads the URDF (its collision meshes) and the SRDF's disabled collision pairs, and "
           "generates the sphere model (or reads it from the cache).\n\n"
           ">>> panda = pickplan.Robot('data/robots/panda/panda.urdf', "
           "'data/robots/panda/panda.srdf')")
      .def_property_readonly("name", [](const Robot& r) { return r.model().name; })
      .def_property_readonly("dof", [](const Robot& r) { return r.model().dof(); })
      .def_property_readonly("joint_names",
                             [](const Robot& r) {
                               std::vector<std::string> n;
                               for (int j : r.model().q_joints) n.push_back(r.model().joints[j].name);
                               return n;
                             },
                             "names of the entries of q")
      .def_property_readonly("link_names",
                             [](const Robot& r) {
                               std::vector<std::string> n;
                               for (const auto& l : r.model().links) n.push_back(l.name);
                               return n;
                             })
      .def_property_readonly("lower",
                             [](const Robot& r) {
                               std::vector<double> v;
                               for (int j : r.model().q_joints) v.push_back(r.model().joints[j].lower);
                               return v;
                             },
                             "lower joint limits (rad or m), q order")
      .def_property_readonly("upper",
                             [](const Robot& r) {
                               std::vector<double> v;
                               for (int j : r.model().q_joints) v.push_back(r.model().joints[j].upper);
                               return v;
                             })
      .def(
          "link_pose",
          [](const Robot& r, const py::handle& q, const std::string& link) {
            const auto v = configuration(r, q);
            robot::RobotData data(r.model());
            robot::forward_kinematics(r.model(), data, v);
            return matrix_of(data.link_poses[link_index(r, link)]);
          },
          py::arg("q"), py::arg("link"), "4 × 4 pose of `link` in the base frame at q")
      .def(
          "fk",
          [](const Robot& r, const py::handle& q) {
            const auto v = configuration(r, q);
            robot::RobotData data(r.model());
            robot::forward_kinematics(r.model(), data, v);
            py::dict out;
            for (std::size_t i = 0; i < r.model().links.size(); ++i)
              out[py::str(r.model().links[i].name)] = matrix_of(data.link_poses[i]);
            return out;
          },
          py::arg("q"), "every link's 4 × 4 pose in the base frame at q: {link name: matrix}")
      .def(
          "jacobian",
          [](const Robot& r, const py::handle& q, const std::string& link,
             const Eigen::Vector3d& point) {
            const auto v = configuration(r, q);
            robot::RobotData data(r.model());
            robot::forward_kinematics(r.model(), data, v);
            Eigen::Matrix<double, 6, Eigen::Dynamic> J;
            robot::jacobian(r.model(), data, link_index(r, link), point, J);
            return Eigen::MatrixXd(J);
          },
          py::arg("q"), py::arg("link"), py::arg("point") = Eigen::Vector3d::Zero(),
          "6 × dof geometric Jacobian (linear; angular, base frame) of `point` (in the link's "
          "frame) on `link` at q")
      .def("ik", &inverse_kinematics, py::arg("target"), py::arg("link"),
           py::arg("seed") = py::none(), py::arg("tip_offset") = Eigen::Matrix4d::Identity(),
           py::arg("method") = "auto", py::arg("max_solutions") = 8, py::arg("timeout_s") = 0.05,
           py::arg("random_seed") = 0,
           "Joint configurations that put `link` (times `tip_offset`, 4 × 4 in the link) at "
           "`target` (4 × 4, base frame): {'method': 'analytic' | 'numeric', 'status': 'ok' | "
           "'timeout' | 'no_result', 'solutions': [q, ...] (nearest the seed first), 'time_s'}. "
           "method 'auto' uses the closed form where the chain has one (UR-type 6R, Panda-kind "
           "7R with the seed's last joint, 5R), else numeric IK seeded with `seed` and "
           "`random_seed` restarts.\n\n"
           ">>> sol = panda.ik(panda.link_pose(q, 'panda_link8'), 'panda_link8', seed=q)");

  m.def(
      "generate_acm",
      [](const Robot& rb, int samples, std::uint64_t seed, double budget_s) {
        if (samples < 1 || samples > collision::kMaxAcmSamples)
          throw py::value_error("samples: give 1 ... " + std::to_string(collision::kMaxAcmSamples));
        collision::AcmSettings s;
        s.samples = samples;
        s.seed = seed;
        s.budget_s = budget_s;
        collision::AcmResult res;
        {
          py::gil_scoped_release free;
          collision::check_acm_size(rb.model());
          const auto links = collision::make_robot_bodies(rb.model(), {});
          res = collision::generate_acm(rb.model(), links, s);
        }
        py::list disabled;
        for (const auto& e : res.disabled)
          disabled.append(py::dict(py::arg("link1") = rb.model().links[e.link_a].name,
                                   py::arg("link2") = rb.model().links[e.link_b].name,
                                   py::arg("reason") = std::string(collision::to_string(e.reason)),
                                   py::arg("collisions") = e.collisions));
        return py::dict(py::arg("disabled") = disabled, py::arg("checked_pairs") = res.checked_pairs,
                        py::arg("samples") = res.samples,
                        py::arg("budget_exhausted") = res.budget_exhausted,
                        py::arg("seed") = res.seed, py::arg("time_s") = res.time_s,
                        py::arg("srdf") = collision::acm_to_srdf(rb.model(), res));
      },
      py::arg("robot"), py::arg("samples") = 10000, py::arg("seed") = 0,
      py::arg("budget_s") = std::numeric_limits<double>::infinity(),
      "`pickplan robot acm`: the self-collision matrix from random configurations (exact FCL "
      "checks): the pairs to disable (Adjacent, Default, Always, Never) and the SRDF text.");

  py::class_<Checker>(m, "CollisionChecker",
                      "Collision checks of a robot against a MoveIt planning scene (and itself).")
      .def(py::init<const Robot&, const std::optional<std::string>&, const std::string&>(),
           py::arg("robot"), py::arg("scene") = py::none(), py::arg("kind") = "spheres",
           "scene: a MoveIt PlanningScene YAML (None: no obstacles); kind: 'spheres' (the fast "
           "checker; conservative by its sphere cover) or 'fcl' (exact meshes).")
      .def_property_readonly("dof", &Checker::dof)
      .def("in_collision", &Checker::in_collision, py::arg("q"),
           "True when the robot at q touches the scene or itself")
      .def("in_collision_batch", &Checker::in_collision_batch, py::arg("qs"),
           "(n, dof) configurations → (n,) bool array, True where one collides (GIL released)")
      .def("native_batch_seconds", &Checker::native_batch_seconds, py::arg("qs"),
           py::arg("repeats") = 5, "the batch check of qs timed inside C++ (best of repeats), s")
      .def("native_single_seconds", &Checker::native_single_seconds, py::arg("qs"),
           py::arg("repeats") = 5,
           "qs checked one configuration at a time inside C++ (best of repeats): s per check");
}

}  // namespace pickplan::python
