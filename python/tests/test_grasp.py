"""Hands and grasp evaluation from Python: the same numbers as `pickplan grasp eval`."""
import numpy as np
import pytest

import pickplan
from conftest import cli_json


def pose_matrix(x, y, z, qx, qy, qz, qw):
    q = np.array([qw, qx, qy, qz]) / np.linalg.norm([qw, qx, qy, qz])
    w, a, b, c = q
    R = np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - c * w), 2 * (a * c + b * w)],
                  [2 * (a * b + c * w), 1 - 2 * (a * a + c * c), 2 * (b * c - a * w)],
                  [2 * (a * c - b * w), 2 * (b * c + a * w), 1 - 2 * (a * a + b * b)]])
    m = np.eye(4)
    m[:3, :3] = R
    m[:3, 3] = [x, y, z]
    return m


def test_hands():
    names = pickplan.hand_names()
    assert "franka_hand" in names and "barrett_bh8" in names
    franka = pickplan.Hand("franka_hand")
    assert franka.max_aperture == pytest.approx(0.08)
    assert "open" in franka.preshapes and franka.default_preshape in franka.preshapes
    with pytest.raises(pickplan.InputError, match="franka_hnd"):
        pickplan.Hand("franka_hnd")


@pytest.mark.parametrize("hand,pose,approach", [
    ("franka_hand", (0.002, 0.015, 0, 1, 0, 0, 0), False),
    ("barrett_bh8", (0.002, 0.015, 0.2, 1, 0, 0, 0), True),
])
def test_evaluation_matches_the_cli(src, hand, pose, approach):
    path = str(src / "data/objects/bracket.stl")
    mesh, _ = pickplan.load_mesh(path)
    got = pickplan.evaluate_grasp(mesh, pickplan.Hand(hand), pose_matrix(*pose), approach=approach)
    args = ["grasp", "eval", path, "--hand", hand, "--pose", " ".join(map(str, pose))]
    cli = cli_json(src, *(args + (["--approach"] if approach else [])))
    for key in ("force_closure", "valid", "collision", "fingers_touching", "preshape"):
        assert got[key] == cli[key], key
    assert got["epsilon"] == pytest.approx(cli["epsilon"], rel=1e-9, abs=1e-12)
    assert len(got["contacts"]) == len(cli["contacts"])
    for a, b in zip(got["contacts"], cli["contacts"]):
        assert a["link"] == b["link"] and a["finger"] == b["finger"]
        assert np.allclose(a["point_m"], b["point_m"], atol=1e-12)
    assert np.allclose(got["joint_values"], cli["joint_values"], atol=1e-12)


def test_evaluation_bad_input(src):
    mesh, _ = pickplan.load_mesh(str(src / "data/objects/bracket.stl"))
    franka = pickplan.Hand("franka_hand")
    with pytest.raises(ValueError, match="pose: expected a 4 x 4 rigid transform"):
        pickplan.evaluate_grasp(mesh, franka, np.ones((4, 4)))
    with pytest.raises(pickplan.InputError, match="opn"):
        pickplan.evaluate_grasp(mesh, franka, np.eye(4), preshape="opn")
    with pytest.raises(ValueError, match="friction"):
        pickplan.evaluate_grasp(mesh, franka, np.eye(4), friction=-1)


def test_planning_matches_the_cli_and_repeats_with_the_seed(src):
    path = str(src / "data/objects/bracket.stl")
    mesh, _ = pickplan.load_mesh(path)
    franka = pickplan.Hand("franka_hand")
    assert "medial-grid" in pickplan.planner_names()
    obj = pickplan.GraspObject(mesh)
    assert obj.solid
    r = pickplan.plan_grasps(obj, franka, "antipodal", n=10, seed=3, budget_s=30)
    cli = cli_json(src, "grasps", "plan", path, "--hand", "franka_hand", "--planner", "antipodal",
                   "--n", "10", "--seed", "3", "--budget", "30")
    assert r["status"] == cli["status"] == "ok"
    for key in ("candidates", "force_closure", "distinct_fc", "collision_rejected", "missed"):
        assert r[key] == cli[key], key
    assert [g["rank"] for g in r["grasps"]] == list(range(1, 11))
    for a, b in zip(r["grasps"], cli["grasps"]):
        assert a["epsilon"] == pytest.approx(b["epsilon"], rel=1e-12)
        assert a["candidate_index"] == b["candidate_index"]
    again = pickplan.plan_grasps(mesh, franka, "antipodal", n=10, seed=3, budget_s=30)
    assert [g["candidate_index"] for g in again["grasps"]] == [g["candidate_index"] for g in r["grasps"]]
    with pytest.raises(pickplan.InputError, match="medial-grd"):
        pickplan.plan_grasps(obj, franka, "medial-grd")
    with pytest.raises(ValueError, match="n: must be at least 1"):
        pickplan.plan_grasps(obj, franka, "antipodal", n=0)


def test_simulation_matches_the_cli(src, tmp_path):
    path = str(src / "data/objects/bracket.stl")
    mesh, _ = pickplan.load_mesh(path)
    franka = pickplan.Hand("franka_hand")
    plan = pickplan.plan_grasps(mesh, franka, "medial-grid", n=3, seed=3)
    sim = pickplan.GraspSimulator(mesh, franka, mass=0.02)
    assert sim.mass_kg == pytest.approx(0.02)
    assert sim.decomposition["pieces"] >= 2 and "<mujoco" in sim.mjcf
    grasps_file = tmp_path / "g.json"
    import json
    cli_plan = cli_json(src, "grasps", "plan", path, "--hand", "franka_hand", "--planner", "medial-grid",
                        "--n", "3", "--seed", "3")
    grasps_file.write_text(json.dumps(cli_plan))
    cli = cli_json(src, "sim", "grasp", path, "--hand", "franka_hand", "--grasps", str(grasps_file),
                   "--mass", "0.02")
    for g, c in zip(plan["grasps"], cli["results"]):
        r = sim.simulate(g["pose"], preshape_q=g["preshape_q"])
        assert r["holds"] == c["holds"] and r["steps"] == c["steps"]
        assert r["max_translation_m"] == pytest.approx(c["max_translation_m"], abs=1e-9)
    with pytest.raises(ValueError, match="not both"):
        sim.simulate(np.eye(4), preshape_q=[0.04], preshape="open")


def test_typed_settings_reach_the_generator(src):
    mesh, _ = pickplan.load_mesh(str(src / "data/objects/bracket.stl"))
    franka = pickplan.Hand("franka_hand")
    s = pickplan.MedialGridSettings()
    assert s.common.balls.samples == 500  # the C++ defaults
    s.common.balls.samples = 200
    r = pickplan.plan_grasps(mesh, franka, "medial-grid", n=5, settings=s)
    assert r["settings"]["samples"] == 200  # the settings the run records
    assert pickplan.plan_grasps(mesh, franka, "medial-grid", n=5)["settings"]["samples"] == 500
    a = pickplan.AntipodalSettings()
    a.aperture_fraction = 0.5
    narrow = pickplan.plan_grasps(mesh, franka, "antipodal", n=5, settings=a)
    assert narrow["settings"]["aperture_fraction"] == 0.5
    with pytest.raises(pickplan.InputError):
        pickplan.plan_grasps(mesh, franka, "antipodal", settings=pickplan.MedialSettings())
    with pytest.raises(ValueError, match="settings: give a planner"):
        pickplan.plan_grasps(mesh, franka, "antipodal", settings={"depth": 1})
