"""The viewer from Python: the GLB `pickplan view` shows, built from plan_grasps' dicts and a
Robot, and the stand-alone page export."""
import base64
import json
import struct

import numpy as np
import pytest

import pickplan


def parse_glb(data):
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON" and json_len % 4 == 0
    gltf = json.loads(data[20:20 + json_len])
    bin_len, kind = struct.unpack_from("<I4s", data, 20 + json_len)
    assert kind == b"BIN\0" and 28 + json_len + bin_len == len(data)
    return gltf


@pytest.fixture(scope="module")
def planned(src):
    mesh, _ = pickplan.load_mesh(str(src / "data/objects/bracket.stl"))
    hand = pickplan.Hand("franka_hand")
    plan = pickplan.plan_grasps(mesh, hand, "antipodal", n=20, seed=5)
    assert len(plan["grasps"]) == 20
    return mesh, hand, plan


def test_grasps_in_the_glb_carry_their_epsilon(planned):
    mesh, hand, plan = planned
    gltf = parse_glb(pickplan.view_glb(mesh, "bracket", hand=hand, grasps=plan["grasps"]))
    meta = gltf["scenes"][0]["extras"]["pickplan"]
    assert [g["epsilon"] for g in meta["grasps"]] == [g["epsilon"] for g in plan["grasps"]]
    assert [g["index"] for g in meta["grasps"]] == [g["index"] for g in plan["grasps"]]
    names = {n["name"] for n in gltf["nodes"]}
    assert {"object", "object-mesh", "grasp-0", "grasp-19", "contacts-0"} <= names
    assert meta["hand"]["name"] == "franka_hand"
    # The contacts drawn are the planner's.
    assert meta["grasps"][0]["contacts"][0]["point_m"] == pytest.approx(
        list(plan["grasps"][0]["contacts"][0]["point_m"]))


def test_export_writes_a_page_holding_the_glb(planned, tmp_path):
    mesh, hand, plan = planned
    out = pickplan.export_view(str(tmp_path / "view"), mesh, "bracket", hand=hand, grasps=plan["grasps"])
    glb = (tmp_path / "view/scene.glb").read_bytes()
    assert out["bytes"] == len(glb) and out["glb"].endswith("scene.glb")
    html = (tmp_path / "view/index.html").read_text()
    assert base64.b64encode(glb).decode() in html
    assert 'src="bundle.js"' not in html


def test_robot_at_a_configuration_and_a_scene(src, panda):
    q = np.array([0, -0.78, 0, -2.36, 0, 1.57, 0.78, 0.04])
    gltf = parse_glb(pickplan.view_glb(robot=panda, q=q, scene=str(src / "data/scenes/panda_table.yaml")))
    meta = gltf["scenes"][0]["extras"]["pickplan"]
    assert meta["robot"]["q"] == pytest.approx(q.tolist())
    assert meta["scene"]["objects"]
    assert any(n["name"].startswith("robot-panda_link") for n in gltf["nodes"])


def test_bad_input_names_the_argument(planned, panda):
    mesh, hand, plan = planned
    with pytest.raises(ValueError, match="q: expected 8 joint values"):
        pickplan.view_glb(robot=panda, q=np.zeros(3))
    with pytest.raises(ValueError, match="give their hand"):
        pickplan.view_glb(mesh, grasps=plan["grasps"])
    with pytest.raises(ValueError, match=r"grasps\[0\]"):
        pickplan.view_glb(mesh, hand=hand, grasps=[{"pose": np.eye(4)}])
    with pytest.raises(ValueError, match="nothing to show"):
        pickplan.view_glb()
    with pytest.raises(ValueError, match="give robot="):
        pickplan.view_glb(mesh, q=np.zeros(8))
