// The viewer from Python: the scene `pickplan view` shows, as GLB bytes or exported as a
// stand-alone page (docs/viewer.md).
#include <pybind11/stl.h>

#include <filesystem>

#include "bindings.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/viewer/grasp_record.hpp"
#include "pickplan/viewer/page.hpp"
#include "pickplan/viewer/view_scene.hpp"

namespace pickplan::python {
namespace {

using nlohmann::json;

/// Everything a view holds, kept alive while the GLB is written.
struct ViewInputs {
  viewer::ViewContent content;
  std::optional<collision::Scene> scene;
  std::optional<robot::JointTrajectory> trajectory;
};

// A grasp dict (plan_grasps' and GraspDatabase's) as the JSON record the CLI reads: numpy
// arrays become lists.
json record_of(const py::handle& grasp) {
  const auto dumps = py::module_::import("json").attr("dumps");
  const auto tolist = py::cpp_function([](const py::object& o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error("not JSON serialisable: " + std::string(py::str(o.get_type())));
  });
  return json::parse(dumps(grasp, py::arg("default") = tolist).cast<std::string>());
}

std::vector<viewer::ViewGrasp> view_grasps(const py::iterable& grasps, const hand::HandModel& h) {
  std::vector<viewer::ViewGrasp> out;
  long position = 0;
  for (const auto& g : grasps) {
    const std::string where = "grasps[" + std::to_string(position) + "]";
    if (!py::isinstance<py::dict>(g) || !g.contains("pose") || !g.contains("preshape_q"))
      throw py::value_error(where +
                            ": expected a grasp dict with 'pose' (4 x 4) and "
                            "'preshape_q' (as pickplan.plan_grasps returns)");
    const Eigen::Isometry3d pose =
        rigid_pose(g["pose"].cast<Eigen::Matrix4d>(), (where + "['pose']").c_str());
    const auto q = g["preshape_q"].cast<std::vector<double>>();
    if (static_cast<int>(q.size()) != h.dof())
      throw py::value_error(where + "['preshape_q']: " + std::to_string(q.size()) +
                            " values but hand '" + h.name + "' has " + std::to_string(h.dof()) +
                            " joints");
    const auto index = g.contains("index") ? g["index"].cast<long>() : position;
    out.push_back(viewer::grasp_from_record(record_of(g), index, pose, q, h.dof(), where));
    ++position;
  }
  return out;
}

py::bytes view_glb(ViewInputs& in, const geometry::TriangleMesh* mesh, const std::string& name,
                   const Hand* hand, const py::object& grasps, const Robot* robot,
                   const py::object& q, const py::object& trajectory,
                   const std::optional<std::string>& scene,
                   const std::optional<Eigen::Matrix4d>& object_pose) {
  auto& c = in.content;
  c.object = mesh;
  c.object_name = name;
  c.title = "pickplan view: " + name;
  if (object_pose) c.object_pose = rigid_pose(*object_pose, "object_pose");
  if (!grasps.is_none()) {
    if (hand == nullptr) throw py::value_error("grasps: give their hand (hand=pickplan.Hand(...))");
    c.hand = hand->h.get();
    c.grasps = view_grasps(grasps, *hand->h);
  }
  if (robot != nullptr) {
    c.robot = &robot->model();
    if (!q.is_none()) c.q = configuration(*robot, q);
  } else if (!q.is_none() || !trajectory.is_none()) {
    throw py::value_error("q and trajectory pose a robot: give robot=pickplan.Robot(...)");
  }
  if (!trajectory.is_none()) {
    in.trajectory = robot::parse_trajectory_json(record_of(trajectory).dump(), "trajectory");
    c.trajectory = &*in.trajectory;
  }
  if (scene) {
    in.scene = collision::load_planning_scene(*scene);
    c.scene = &*in.scene;
  }
  std::string glb;
  {
    py::gil_scoped_release free;
    glb = viewer::build_view_glb(c);
  }
  return py::bytes(glb);
}

}  // namespace

void add_view(py::module_& m) {
  const char* args_doc =
      "mesh: the object (pickplan.Mesh) and name its label; hand + grasps: grasp dicts as "
      "pickplan.plan_grasps or GraspDatabase return (pose 4 x 4 in the object frame, "
      "preshape_q, final_q, epsilon, contacts); robot (pickplan.Robot) at q, or moving along "
      "trajectory (a JointTrajectory dict, as plan_motion returns); scene: a MoveIt "
      "PlanningScene YAML path; object_pose: the object in the world (4 x 4).";
  m.def(
      "view_glb",
      [](const geometry::TriangleMesh* mesh, const std::string& name, const Hand* hand,
         const py::object& grasps, const Robot* robot, const py::object& q,
         const py::object& trajectory, const std::optional<std::string>& scene,
         const std::optional<Eigen::Matrix4d>& object_pose) {
        ViewInputs in;
        return view_glb(in, mesh, name, hand, grasps, robot, q, trajectory, scene, object_pose);
      },
      py::arg("mesh") = nullptr, py::arg("name") = "object", py::arg("hand") = nullptr,
      py::arg("grasps") = py::none(), py::arg("robot") = nullptr, py::arg("q") = py::none(),
      py::arg("trajectory") = py::none(), py::arg("scene") = py::none(),
      py::arg("object_pose") = py::none(),
      (std::string("The scene `pickplan view` shows, as glTF 2.0 binary (GLB) bytes. ") + args_doc +
       "\n\n>>> glb = pickplan.view_glb(mesh, hand=franka, grasps=plan['grasps'])")
          .c_str());
  m.def(
      "export_view",
      [](const std::string& directory, const geometry::TriangleMesh* mesh, const std::string& name,
         const Hand* hand, const py::object& grasps, const Robot* robot, const py::object& q,
         const py::object& trajectory, const std::optional<std::string>& scene,
         const std::optional<Eigen::Matrix4d>& object_pose) {
        ViewInputs in;
        const std::string glb =
            view_glb(in, mesh, name, hand, grasps, robot, q, trajectory, scene, object_pose);
        const auto page = viewer::load_page_assets();
        viewer::export_view(directory, page, in.content.title, glb);
        const std::filesystem::path dir(directory);
        py::dict d;
        d["index_html"] = (dir / "index.html").string();
        d["glb"] = (dir / "scene.glb").string();
        d["bytes"] = glb.size();
        return d;
      },
      py::arg("directory"), py::arg("mesh") = nullptr, py::arg("name") = "object",
      py::arg("hand") = nullptr, py::arg("grasps") = py::none(), py::arg("robot") = nullptr,
      py::arg("q") = py::none(), py::arg("trajectory") = py::none(), py::arg("scene") = py::none(),
      py::arg("object_pose") = py::none(),
      (std::string("`pickplan view --export DIRECTORY`: writes DIRECTORY/index.html (opens from "
                   "file://) and DIRECTORY/scene.glb; returns {index_html, glb, bytes}. ") +
       args_doc +
       " The page comes from the build ($PICKPLAN_VIEWER_DIR overrides where it is looked "
       "for).\n\n>>> pickplan.export_view('view', mesh, hand=franka, grasps=plan['grasps'])")
          .c_str());
}

}  // namespace pickplan::python
