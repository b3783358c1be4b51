"""Robots from Python: kinematics against known answers and finite differences, collision
checks single and batched, the sphere checker conservative against FCL, and the overhead of
calling from Python."""
import time

import numpy as np
import pytest

import pickplan


def random_q(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    return lo + rng.random((n, robot.dof)) * (hi - lo)


def test_panda_kinematics(panda):
    assert panda.dof == 8 and panda.joint_names[0] == "panda_joint1"
    flange = panda.link_pose(np.zeros(panda.dof), "panda_link8")
    # The Panda at zero: flange at x = a7 = 0.088, z = d1 + d3 + d5 - d_flange.
    assert flange[:3, 3] == pytest.approx([0.088, 0, 0.333 + 0.316 + 0.384 - 0.107], abs=1e-9)
    poses = panda.fk(np.zeros(panda.dof))
    assert np.allclose(poses["panda_link8"], flange)
    q = random_q(panda, 1, 3)[0]
    J = panda.jacobian(q, "panda_link8")
    assert J.shape == (6, panda.dof)
    h = 1e-6
    for j in range(panda.dof):
        dq = np.zeros(panda.dof)
        dq[j] = h
        dp = (panda.link_pose(q + dq, "panda_link8")[:3, 3] - panda.link_pose(q - dq, "panda_link8")[:3, 3]) / (2 * h)
        assert np.allclose(J[:3, j], dp, atol=1e-6), j
    with pytest.raises(ValueError, match="q: expected 8 joint values"):
        panda.link_pose([0, 0], "panda_link8")
    with pytest.raises(ValueError, match="link 'hand9': not a link"):
        panda.link_pose(np.zeros(panda.dof), "hand9")


def test_ik_reaches_the_pose_closed_form_and_numeric(panda):
    for i, q in enumerate(random_q(panda, 20, 5)):
        target = panda.link_pose(q, "panda_link8")
        for method in ("auto", "numeric"):
            r = panda.ik(target, "panda_link8", seed=q, method=method, random_seed=i)
            assert r["status"] == "ok", (method, r)
            assert r["method"] == ("analytic" if method == "auto" else "numeric")
            # Closed form: verified to 1 um / 1 urad; numeric: its tolerances (0.1 mm, 1 mrad).
            pos_tol, rot_tol = (1e-6, 1e-5) if method == "auto" else (1.5e-4, 1.5e-3)
            for s in r["solutions"]:
                reached = panda.link_pose(s, "panda_link8")
                assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < pos_tol
                assert np.abs(reached[:3, :3] - target[:3, :3]).max() < rot_tol
    far = np.eye(4)
    far[:3, 3] = [3, 0, 0]
    assert panda.ik(far, "panda_link8")["status"] == "no_result"
    with pytest.raises(ValueError, match="target: expected a 4 x 4 rigid transform"):
        panda.ik(2 * np.eye(4), "panda_link8")
    with pytest.raises(ValueError, match="has no closed form"):
        panda.ik(np.eye(4), "panda_link3", method="analytic")


def test_batch_and_single_checks_agree_and_spheres_are_conservative(panda, src):
    scene = str(src / "data/scenes/panda_table.yaml")
    spheres = pickplan.CollisionChecker(panda, scene)
    fcl = pickplan.CollisionChecker(panda, scene, kind="fcl")
    qs = random_q(panda, 400, 1)
    batch = spheres.in_collision_batch(qs)
    assert batch.dtype == bool and batch.shape == (400,)
    assert [spheres.in_collision(q) for q in qs] == list(batch)
    exact = fcl.in_collision_batch(qs)
    assert not np.any(exact & ~batch), "the sphere cover missed a collision FCL sees"
    assert 0 < batch.sum() < len(qs)
    with pytest.raises(ValueError, match=r"qs: expected shape \(n, 8\)"):
        spheres.in_collision_batch(np.zeros((3, 7)))
    with pytest.raises(ValueError, match="kind 'bullet'"):
        pickplan.CollisionChecker(panda, scene, kind="bullet")
    with pytest.raises(pickplan.InputError):
        pickplan.CollisionChecker(panda, str(src / "no_such_scene.yaml"))


def test_calling_from_python_costs_little(panda, src):
    # Loose bounds for a busy test machine; python/bench/bench_overhead.py prints the figures.
    checker = pickplan.CollisionChecker(panda, str(src / "data/scenes/panda_table.yaml"))
    qs = random_q(panda, 10000, 2)
    native = checker.native_batch_seconds(qs, repeats=5)
    best = min(_timed(lambda: checker.in_collision_batch(qs)) for _ in range(5))
    assert best <= 1.25 * native + 2e-4, (best, native)
    few = qs[:2000]
    native_one = checker.native_single_seconds(few, repeats=3)
    per_call = min(_timed(lambda: [checker.in_collision(q) for q in few]) for _ in range(3)) / len(few)
    assert per_call - native_one < 10e-6, (per_call, native_one)


def _timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def test_motion_plans_a_free_trajectory_at_the_table(panda, src):
    scene = str(src / "data/scenes/panda_table.yaml")
    exact = pickplan.CollisionChecker(panda, scene, kind="fcl")
    qs = random_q(panda, 200, 11)
    free = qs[~exact.in_collision_batch(qs)]
    start, goal = free[0], free[1]
    assert "rrtc" in pickplan.motion_planner_names()
    r = pickplan.plan_motion(panda, start, goal, scene=scene, seed=4, budget_s=5)
    assert r["status"] == "solved", r["message"]
    path, short = r["path"], r["simplified_path"]
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert r["simplified_length"] <= r["path_length"] + 1e-12
    points = r["trajectory"]["points"]
    assert points[0]["time_from_start"] == 0 and r["duration_s"] > 0
    samples = np.array([p["positions"] for p in points])
    assert not exact.in_collision_batch(samples).any()
    again = pickplan.plan_motion(panda, start, goal, scene=scene, seed=4, budget_s=5)
    assert np.array_equal(again["path"], path)
    blocked = pickplan.plan_motion(panda, qs[exact.in_collision_batch(qs)][0], goal, scene=scene)
    assert blocked["status"] == "invalid_start" and blocked["message"]
    with pytest.raises(pickplan.InputError, match="rrt-fast"):
        pickplan.plan_motion(panda, start, goal, planner="rrt-fast")


def test_acm_matches_the_cli(src):
    import subprocess, os, pathlib
    urdf = str(src / "data/robots/panda/panda.urdf")
    robot = pickplan.Robot(urdf)
    r = pickplan.generate_acm(robot, samples=300, seed=1)
    exe = pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "apps/pickplan/pickplan"
    cli = subprocess.run([str(exe), "robot", "acm", urdf, "--samples", "300", "--seed", "1"],
                         check=True, capture_output=True, text=True).stdout
    assert r["srdf"] == cli
    assert r["samples"] == 300 and not r["budget_exhausted"]
    assert {d["reason"] for d in r["disabled"]} <= {"Adjacent", "Default", "Always", "Never"}
