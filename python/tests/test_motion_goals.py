"""plan_motion with pose goals, grasp-set goals (IK-RRT) and Grasp-RRT: the CLI's answers."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import pickplan
from conftest import cli_json

START = [-0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04]
START_YAML = (
    "group_name: arm\nallowed_planning_time: 2.0\nstart_state:\n  joint_state:\n"
    "    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, "
    "panda_joint7, panda_finger_joint1]\n"
    "    position: [-0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04]\n")
OBJECT_POSE = np.eye(4)
OBJECT_POSE[:3, 3] = [0.45, 0.3, 0.2]


def rotation(q):
    x, y, z, w = (q[k] for k in "xyzw")
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose_matrix(p):
    T = np.eye(4)
    T[:3, :3] = rotation(p["orientation"])
    T[:3, 3] = [p["position"][k] for k in "xyz"]
    return T


@pytest.fixture(scope="module")
def setup(src, tmp_path_factory):
    d = tmp_path_factory.mktemp("goals")
    (d / "start.yaml").write_text(START_YAML)
    grasps = cli_json(src, "grasps", "plan", str(src / "data/objects/bracket.stl"), "--hand", "franka_hand",
                      "--planner", "medial-grid", "--n", "30")
    (d / "grasps.json").write_text(json.dumps(grasps))
    robot = ["--robot", str(src / "data/robots/panda/panda.urdf"), "--srdf", str(src / "data/robots/panda/panda.srdf"),
             "--scene", str(src / "data/scenes/panda_table.yaml"), "--request", str(d / "start.yaml")]
    obj = ["--hand", "franka_hand", "--palm-link", "panda_hand", "--object", str(src / "data/objects/bracket.stl"),
           "--object-pose", "0.45 0.3 0.2 0 0 0 1"]
    return {"dir": d, "grasps": grasps, "robot": robot, "object": obj,
            "mesh": pickplan.load_mesh(str(src / "data/objects/bracket.stl"))[0],
            "scene": str(src / "data/scenes/panda_table.yaml")}


@pytest.mark.parametrize("planner", ["ikrrt", "rrtc"])
def test_a_grasp_set_is_reached_as_by_the_cli(src, panda, setup, planner):
    c = cli_json(src, "plan", *setup["robot"], "--planner", planner, "--grasps", str(setup["dir"] / "grasps.json"),
                 *setup["object"], "--seed", "2")
    poses = [pose_matrix(g["pose"]) for g in setup["grasps"]["grasps"]]
    r = pickplan.plan_motion(panda, START, scene=setup["scene"], planner=planner, budget_s=2, seed=2,
                             grasps=poses, hand=pickplan.Hand("franka_hand"), object=setup["mesh"],
                             object_pose=OBJECT_POSE, palm_link="panda_hand", group="arm")
    assert r["status"] == c["status"] == "solved"
    for k in ("pose_goals", "goal_link", "goal_index", "grasp_index", "path_length"):
        assert r[k] == c[k], k
    assert np.array_equal(r["path"], np.array(c["path"]))
    assert r["ik"]["analytic"] and r["ik"]["goals"] == c["ik"]["goals"]
    assert len(r["trajectory"]["points"]) >= 2


def test_plan_grasps_dicts_are_grasp_goals(panda, setup):
    franka = pickplan.Hand("franka_hand")
    planned = pickplan.plan_grasps(setup["mesh"], franka, "medial-grid", n=30)
    args = dict(scene=setup["scene"], planner="ikrrt", budget_s=2, seed=2, hand=franka, object=setup["mesh"],
                object_pose=OBJECT_POSE, palm_link="panda_hand", group="arm")
    r = pickplan.plan_motion(panda, START, grasps=planned["grasps"], **args)
    assert r["status"] == "solved" and r["pose_goals"] == len(planned["grasps"])
    g = planned["grasps"][r["grasp_index"]]
    hand_pose = panda.link_pose(r["path"][-1], "panda_hand") @ franka.tcp
    assert np.allclose(hand_pose, OBJECT_POSE @ g["pose"], atol=1e-5)
    again = pickplan.plan_motion(panda, START, grasps=planned["grasps"], **args)
    assert np.array_equal(again["path"], r["path"])


def test_grasp_rrt_finds_the_clis_grasp(src, panda, setup):
    c = cli_json(src, "plan", *setup["robot"], "--planner", "grasp-rrt", *setup["object"], "--seed", "3")
    r = pickplan.plan_motion(panda, START, scene=setup["scene"], planner="grasp-rrt", budget_s=2, seed=3,
                             hand=pickplan.Hand("franka_hand"), object=setup["mesh"], object_pose=OBJECT_POSE,
                             palm_link="panda_hand", group="arm")
    assert r["status"] == c["status"] == "solved"
    assert r["grasp_search"]["kept"] == c["grasp_search"]["kept"] and "pose_goals" not in r
    assert r["grasp"]["epsilon"] == pytest.approx(c["grasp"]["epsilon"], rel=1e-12)
    assert r["grasp"]["pose"].shape == (4, 4) and r["grasp"]["force_closure"]
    assert np.array_equal(r["path"], np.array(c["path"]))


def test_pose_goals_are_the_clis_pose_constraints(src, panda, setup, tmp_path):
    req = tmp_path / "pose.yaml"
    req.write_text(START_YAML + "goal_constraints:\n"
                   "  - position_constraints:\n"
                   "      - link_name: panda_hand\n"
                   "        target_point_offset: {x: 0, y: 0, z: 0.1034}\n"
                   "        constraint_region:\n"
                   "          primitive_poses:\n"
                   "            - position: {x: 0.5, y: 0.3, z: 0.3}\n"
                   "              orientation: {x: 0, y: 0, z: 0, w: 1}\n"
                   "    orientation_constraints:\n"
                   "      - link_name: panda_hand\n"
                   "        orientation: {x: 1, y: 0, z: 0, w: 0}\n")
    robot = setup["robot"][:-1] + [str(req)]
    target = np.eye(4)
    target[:3, :3] = np.diag([1.0, -1.0, -1.0])
    target[:3, 3] = [0.5, 0.3, 0.3]
    tip = np.eye(4)
    tip[2, 3] = 0.1034
    for planner in ("ikrrt", "rrtc"):
        c = cli_json(src, "plan", *robot, "--planner", planner)
        r = pickplan.plan_motion(panda, START, scene=setup["scene"], planner=planner, budget_s=2,
                                 pose_goals=[target], link="panda_hand", tip_offset=tip, group="arm")
        assert r["status"] == c["status"] == "solved" and r["pose_goals"] == c["pose_goals"] == 1
        assert r["goal_link"] == "panda_hand" and r["goal_index"] == 0
        assert np.allclose(panda.link_pose(r["path"][-1], "panda_hand") @ tip, target, atol=1e-5)
        assert np.allclose(r["path"], np.array(c["path"]), atol=1e-9)


def test_bad_goals_name_the_argument(panda, setup):
    franka = pickplan.Hand("franka_hand")
    obj = dict(hand=franka, object=setup["mesh"], object_pose=OBJECT_POSE, palm_link="panda_hand")
    with pytest.raises(ValueError, match="no goal: give goal"):
        pickplan.plan_motion(panda, START)
    with pytest.raises(ValueError, match="more than one goal"):
        pickplan.plan_motion(panda, START, START, pose_goals=[np.eye(4)], link="panda_hand")
    with pytest.raises(ValueError, match="more than one goal"):
        pickplan.plan_motion(panda, START, planner="grasp-rrt", grasps=[np.eye(4)], **obj)
    with pytest.raises(ValueError, match="link: 'panda_hnd' is not a link"):
        pickplan.plan_motion(panda, START, pose_goals=[np.eye(4)], link="panda_hnd")
    with pytest.raises(ValueError, match=r"pose_goals\[1\]: expected a 4 x 4 pose"):
        pickplan.plan_motion(panda, START, pose_goals=[np.eye(4), np.eye(3)], link="panda_hand")
    with pytest.raises(ValueError, match=r"pose_goals\[0\]: expected a 4 x 4 rigid transform"):
        pickplan.plan_motion(panda, START, pose_goals=[np.ones((4, 4))], link="panda_hand")
    with pytest.raises(ValueError, match="pose_goals: holds no pose"):
        pickplan.plan_motion(panda, START, pose_goals=[], link="panda_hand")
    with pytest.raises(ValueError, match="grasps needs hand"):
        pickplan.plan_motion(panda, START, grasps=[np.eye(4)], hand=franka)
    with pytest.raises(ValueError, match=r"grasps\[0\]: a grasp dict without 'pose'"):
        pickplan.plan_motion(panda, START, grasps=[{"epsilon": 1}], **obj)
    with pytest.raises(ValueError, match="palm_link: 'panda_hnd' is not a link"):
        pickplan.plan_motion(panda, START, planner="grasp-rrt", **dict(obj, palm_link="panda_hnd"))
    with pytest.raises(ValueError, match="palm_link: the hand's palm link"):
        pickplan.plan_motion(panda, START, planner="grasp-rrt", **dict(obj, palm_link="", hand=pickplan.Hand("robotiq_2f85")))
    with pytest.raises(ValueError, match="object_pose: expected a 4 x 4 rigid transform"):
        pickplan.plan_motion(panda, START, planner="grasp-rrt", **dict(obj, object_pose=2 * np.eye(4)))
    with pytest.raises(TypeError, match="hand: Optional"):
        pickplan.plan_motion(panda, START, planner="grasp-rrt", **dict(obj, hand="franka_hand"))
    with pytest.raises(TypeError, match="pose_goals: expected a sequence"):
        pickplan.plan_motion(panda, START, pose_goals=3, link="panda_hand")
    with pytest.raises(pickplan.InputError, match="arms"):
        pickplan.plan_motion(panda, START, START, group="arms")


UPRIGHT_GOAL = ("goal_constraints:\n"
                "  - position_constraints:\n"
                "      - link_name: panda_hand\n"
                "        constraint_region:\n"
                "          primitive_poses:\n"
                "            - position: {x: 0.5, y: 0.3, z: 0.3}\n"
                "              orientation: {x: 0, y: 0, z: 0, w: 1}\n"
                "    orientation_constraints:\n"
                "      - link_name: panda_hand\n"
                "        orientation: {x: 1, y: 0, z: 0, w: 0}\n")


def upright_yaml(tol):
    """The request of the CLI's PathConstraintKeepsTheHandPointingDown test."""
    return (START_YAML + UPRIGHT_GOAL +
            "path_constraints:\n  orientation_constraints:\n    - link_name: panda_hand\n"
            "      header: {frame_id: panda_link0}\n"
            "      orientation: {x: 1, y: 0, z: 0, w: 0}\n"
            f"      absolute_x_axis_tolerance: {tol}\n      absolute_y_axis_tolerance: {tol}\n"
            "      absolute_z_axis_tolerance: 3.15\n")


def upright(tol):
    return [{"link": "panda_hand", "orientation": [1, 0, 0, 0], "tolerance": [tol, tol, 3.15],
             "frame": "panda_link0"}]


def rotation_vector(R):
    """log(R) as a rotation vector, by way of a unit quaternion with w >= 0."""
    w = np.sqrt(max(0.0, 1 + np.trace(R))) / 2
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if w > 1e-3:
        v = v / (4 * w)
    else:  # half-turn: the axis from the diagonal
        v = np.sqrt(np.maximum(0.0, (1 + np.diag(R)) / 2 - w * w)) * np.sign(v + (v == 0))
    s = np.linalg.norm(v)
    return np.zeros(3) if s < 1e-15 else 2 * np.arctan2(s, w) * v / s


UPRIGHT_TARGET = np.eye(4)
UPRIGHT_TARGET[:3, :3] = np.diag([1.0, -1.0, -1.0])
UPRIGHT_TARGET[:3, 3] = [0.5, 0.3, 0.3]


def dense(path, n=64):
    """The states of a path's straight edges, n + 1 per edge."""
    return [a + (b - a) * t for a, b in zip(path[:-1], path[1:]) for t in np.linspace(0, 1, n + 1)]


def tilt(panda, q):
    """How far the hand's x and y axes turn away from pointing down (rad, the larger)."""
    err = rotation_vector(UPRIGHT_TARGET[:3, :3].T @ panda.link_pose(q, "panda_hand")[:3, :3])
    return max(abs(err[0]), abs(err[1]))


@pytest.mark.parametrize("planner", ["rrtc", "ikrrt"])
def test_a_path_constraint_gives_the_clis_path_and_holds(src, panda, setup, tmp_path, planner):
    req = tmp_path / "upright.yaml"
    req.write_text(upright_yaml(0.35))
    robot = setup["robot"][:-1] + [str(req)]
    c = cli_json(src, "plan", *robot, "--planner", planner, "--seed", "5")
    r = pickplan.plan_motion(panda, START, scene=setup["scene"], planner=planner, budget_s=2, seed=5,
                             pose_goals=[UPRIGHT_TARGET], link="panda_hand", group="arm",
                             path_constraints=upright(0.35))
    assert r["status"] == c["status"] == "solved"
    assert np.allclose(r["path"], np.array(c["path"]), atol=1e-9)
    assert r["stats"]["nodes"] == c["stats"]["nodes"] and r["certified"] == c["certified"]
    # Held along every edge of the raw path (64 states each), at every state of the simplified
    # path and at every point of the trajectory.
    states = (dense(r["path"]) + list(r["simplified_path"]) +
              [p["positions"] for p in r["trajectory"]["points"]])
    assert max(tilt(panda, q) for q in states) <= 0.35 + 1e-9
    # The same request without the constraint tilts the hand further on its way.
    free = pickplan.plan_motion(panda, START, scene=setup["scene"], planner=planner, budget_s=2, seed=5,
                                pose_goals=[UPRIGHT_TARGET], link="panda_hand", group="arm")
    assert max(tilt(panda, q) for q in dense(free["path"])) > max(tilt(panda, q) for q in dense(r["path"]))


def test_a_tight_path_constraint_refuses_the_start_as_the_cli(src, panda, setup, tmp_path):
    req = tmp_path / "tight.yaml"
    req.write_text(upright_yaml(0.01))
    robot = setup["robot"][:-1] + [str(req)]
    exe = pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "apps/pickplan/pickplan"
    cli = subprocess.run([str(exe), "plan", *robot, "--json"], capture_output=True, text=True)
    assert cli.returncode == 2
    c = json.loads(cli.stdout)
    r = pickplan.plan_motion(panda, START, scene=setup["scene"], pose_goals=[UPRIGHT_TARGET], link="panda_hand",
                             group="arm", path_constraints=upright(0.01))
    assert r["status"] == c["status"] == "invalid_start"
    assert r["message"] == c["message"] and "orientation constraint of link panda_hand" in r["message"]


def test_trajectory_out_writes_the_clis_file(src, panda, setup, tmp_path):
    req = tmp_path / "upright.yaml"
    req.write_text(upright_yaml(0.35))
    robot = setup["robot"][:-1] + [str(req)]
    cli_json(src, "plan", *robot, "--seed", "5", "--no-simplify", "--trajectory-out", str(tmp_path / "cli.json"))
    r = pickplan.plan_motion(panda, START, scene=setup["scene"], budget_s=2, seed=5, simplify=False,
                             pose_goals=[UPRIGHT_TARGET], link="panda_hand", group="arm",
                             path_constraints=upright(0.35), trajectory_out=str(tmp_path / "py.json"))
    assert r["status"] == "solved"
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert json.loads((tmp_path / "py.json").read_text()) == r["trajectory"]
    with pytest.raises(ValueError, match="trajectory_out: needs time_parameterize=True"):
        pickplan.plan_motion(panda, START, START, time_parameterize=False, trajectory_out=str(tmp_path / "x.json"))
    with pytest.raises(pickplan.InputError, match="cannot write the trajectory"):
        pickplan.plan_motion(panda, START, [-0.5] + START[1:], trajectory_out=str(tmp_path / "no/such/dir/t.json"))


def test_path_constraint_defaults_are_the_librarys(panda, setup):
    # Only the link: identity orientation, every axis free (3.5 rad): as no constraint.
    args = dict(scene=setup["scene"], budget_s=2, seed=5, pose_goals=[UPRIGHT_TARGET], link="panda_hand",
                group="arm")
    r = pickplan.plan_motion(panda, START, path_constraints=[{"link": "panda_hand"}], **args)
    assert r["status"] == "solved"
    assert pickplan.plan_motion(panda, START, path_constraints=[], **args)["status"] == "solved"
    # A 3 x 3 rotation and a 4 x 4 pose are the quaternion's constraint.
    q = pickplan.plan_motion(panda, START, path_constraints=upright(0.35), **args)
    for orientation in (UPRIGHT_TARGET[:3, :3], UPRIGHT_TARGET):
        pc = [dict(upright(0.35)[0], orientation=orientation)]
        assert np.array_equal(pickplan.plan_motion(panda, START, path_constraints=pc, **args)["path"], q["path"])


@pytest.mark.parametrize("pc, error, match", [
    ({"link": "panda_hand"}, TypeError, r"path_constraints: expected a list of one constraint dict"),
    ("panda_hand", TypeError, r"path_constraints: expected a list"),
    (3, TypeError, r"path_constraints: expected a list"),
    ([3], TypeError, r"path_constraints\[0\]: expected a dict"),
    ([{"link": "panda_hand"}] * 2, ValueError, r"path_constraints: expected a list of one constraint, got 2"),
    ([{"orientation": [1, 0, 0, 0]}], ValueError, r"path_constraints\[0\]\.link: missing"),
    ([{"link": 3}], TypeError, r"path_constraints\[0\]\.link: expected a link name"),
    ([{"link": "panda_hnd"}], ValueError, r"path_constraints\[0\]\.link: 'panda_hnd' is not a link of robot"),
    ([{"link": "panda_hand", "tolerances": [1, 1, 1]}], ValueError,
     r"path_constraints\[0\]\.tolerances: not a field of a path constraint \(link, orientation, tolerance, frame\)"),
    ([{"link": "panda_hand", "frame": "world"}], ValueError,
     r"path_constraints\[0\]\.frame: 'world': give the orientation in the robot's root frame 'panda_link0'"),
    ([{"link": "panda_hand", "frame": 0}], TypeError, r"path_constraints\[0\]\.frame: expected a frame name"),
    ([{"link": "panda_hand", "orientation": [0, 0, 0, 0]}], ValueError, r"\.orientation: zero quaternion"),
    ([{"link": "panda_hand", "orientation": [0, 0, np.nan, 1]}], ValueError, r"\.orientation: a quaternion"),
    ([{"link": "panda_hand", "orientation": [0, 0, 1]}], ValueError,
     r"path_constraints\[0\]\.orientation: expected a quaternion \[x, y, z, w\], a 3 x 3 rotation or a 4 x 4 pose"),
    ([{"link": "panda_hand", "orientation": np.ones((3, 3))}], ValueError, r"\.orientation: expected a 3 x 3 rotation"),
    ([{"link": "panda_hand", "orientation": 2 * np.eye(4)}], ValueError, r"\.orientation: expected a 4 x 4 rigid"),
    ([{"link": "panda_hand", "orientation": "up"}], ValueError, r"\.orientation: expected an array of numbers"),
    ([{"link": "panda_hand", "tolerance": [0.1, 0.1]}], ValueError, r"path_constraints\[0\]\.tolerance: expected \[rx, ry, rz\]"),
    ([{"link": "panda_hand", "tolerance": 0.1}], ValueError, r"\.tolerance: expected \[rx, ry, rz\]"),
    ([{"link": "panda_hand", "tolerance": [0.1, -0.1, 0.1]}], ValueError, r"\.tolerance: a tolerance is >= 0 \(rad\)"),
    ([{"link": "panda_hand", "tolerance": [0.1, np.inf, 0.1]}], ValueError, r"\.tolerance: a tolerance is >= 0"),
])
def test_bad_path_constraints_name_the_argument(panda, pc, error, match):
    with pytest.raises(error, match=match):
        pickplan.plan_motion(panda, START, START, path_constraints=pc)


def test_a_request_file_is_read_as_the_cli_reads_it(src, panda, setup, tmp_path):
    req = tmp_path / "upright.yaml"
    req.write_text(upright_yaml(0.35))
    robot = setup["robot"][:-1] + [str(req)]
    c = cli_json(src, "plan", *robot, "--seed", "5")
    r = pickplan.plan_motion(panda, scene=setup["scene"], budget_s=2, seed=5, request=str(req))
    assert r["status"] == c["status"] == "solved"
    for k in ("pose_goals", "goal_link", "goal_index"):
        assert r[k] == c[k], k
    assert np.allclose(r["path"], np.array(c["path"]), atol=1e-9)
    kw = pickplan.plan_motion(panda, START, scene=setup["scene"], budget_s=2, seed=5, pose_goals=[UPRIGHT_TARGET],
                              link="panda_hand", group="arm", path_constraints=upright(0.35))
    assert np.allclose(r["path"], kw["path"], atol=1e-9)
    # The start alone, and the grasp set's goals from the arguments.
    (tmp_path / "start.yaml").write_text(START_YAML)
    g = pickplan.plan_motion(panda, scene=setup["scene"], planner="ikrrt", budget_s=2, seed=2,
                             request=str(tmp_path / "start.yaml"),
                             grasps=[pose_matrix(x["pose"]) for x in setup["grasps"]["grasps"]],
                             hand=pickplan.Hand("franka_hand"), object=setup["mesh"], object_pose=OBJECT_POSE,
                             palm_link="panda_hand")
    c = cli_json(src, "plan", *setup["robot"], "--planner", "ikrrt", "--grasps", str(setup["dir"] / "grasps.json"),
                 *setup["object"], "--seed", "2")
    assert g["status"] == c["status"] == "solved" and g["grasp_index"] == c["grasp_index"]
    assert np.array_equal(g["path"], np.array(c["path"]))


def test_a_request_and_the_arguments_it_replaces_are_refused(panda, setup, tmp_path):
    req = tmp_path / "upright.yaml"
    req.write_text(upright_yaml(0.35))
    (tmp_path / "start.yaml").write_text(START_YAML)
    with pytest.raises(ValueError, match=r"start: the request gives the start \(start_state\); drop one"):
        pickplan.plan_motion(panda, START, request=str(req))
    with pytest.raises(ValueError, match=r"goal: the request gives the goals"):
        pickplan.plan_motion(panda, goal=START, request=str(req))
    with pytest.raises(ValueError, match=r"pose_goals: the request gives the goals"):
        pickplan.plan_motion(panda, pose_goals=[UPRIGHT_TARGET], link="panda_hand", request=str(req))
    with pytest.raises(ValueError, match=r"group: the request gives the group \(group_name\)"):
        pickplan.plan_motion(panda, group="arm", request=str(req))
    with pytest.raises(ValueError, match=r"path_constraints: the request gives the path constraint"):
        pickplan.plan_motion(panda, path_constraints=upright(0.2), request=str(req))
    with pytest.raises(pickplan.InputError, match="has goal_constraints and planner='grasp-rrt' gives goals too"):
        pickplan.plan_motion(panda, planner="grasp-rrt", request=str(req), hand=pickplan.Hand("franka_hand"),
                             object=setup["mesh"], object_pose=OBJECT_POSE, palm_link="panda_hand")
    with pytest.raises(pickplan.InputError, match="goal_constraints"):
        pickplan.plan_motion(panda, request=str(tmp_path / "start.yaml"))
    with pytest.raises(ValueError, match=r"start: give the start configuration"):
        pickplan.plan_motion(panda, goal=START)
    # Only the start from the request; the path constraint from the argument.
    r = pickplan.plan_motion(panda, planner="grasp-rrt", request=str(tmp_path / "start.yaml"), budget_s=2, seed=3,
                             scene=setup["scene"], hand=pickplan.Hand("franka_hand"), object=setup["mesh"],
                             object_pose=OBJECT_POSE, palm_link="panda_hand", path_constraints=[])
    assert r["status"] == "solved"
