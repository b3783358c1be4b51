"""plan_motion with pose goals, grasp-set goals (IK-RRT) and Grasp-RRT: the CLI's answers."""
import json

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
