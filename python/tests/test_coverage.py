"""Every CLI subcommand has a typed Python counterpart (not a wrapper that runs the CLI)."""
import os
import pathlib
import re
import subprocess

import pickplan

# CLI subcommand → its Python counterpart (a module attribute, or Class.method).
COUNTERPARTS = {
    "mesh info": "mesh_info",
    "mesh repair": "repair_mesh",
    "mesh generate": "make_box",  # make_box, make_sphere, make_cylinder, make_torus, make_demo_bracket + save_mesh
    "robot check": "check_robot",
    "robot acm": "generate_acm",
    "hand list": "hand_names",
    "hand info": "Hand",
    "grasp eval": "evaluate_grasp",
    "grasps list": "GraspDatabase.grasps",
    "grasps show": "GraspDatabase.grasp",
    "grasps plan": "plan_grasps",
    "grasps export": "export_grasps",
    "grasps eval": "evaluate_grasp",  # a stored grasp's pose (GraspDatabase.grasp) re-scored
    "db build": "build_database",
    "db merge": "merge_databases",
    "plan": "plan_motion",
    "bench motion": "bench_motion",
    "bench pick": "bench_pick",
    "sim grasp": "GraspSimulator",
    "pick": "pick",
    "view": "export_view",  # and view_glb: the page or the GLB the viewer serves
}
# Subcommands whose Python counterpart does not exist yet. Listed here so that the gap is
# visible; the test fails when a listed one gains a counterpart (then move it up) or when a
# subcommand is in neither list.
NOT_YET = {}


def cli():
    return pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "apps/pickplan/pickplan"


def subcommands(path=()):
    out = subprocess.run([str(cli()), *path, "--help"], check=True, capture_output=True, text=True).stdout
    if "Subcommands:" not in out:
        return [" ".join(path)]
    names = []
    for line in out.split("Subcommands:")[1].splitlines()[1:]:
        m = re.match(r"^  (\S+)\s", line)
        if not m:
            break
        names += subcommands(path + (m.group(1),))
    return names


def resolve(name):
    obj = pickplan
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


def test_every_subcommand_has_a_python_counterpart():
    found = subcommands()
    assert "db build" in found and "pick" in found and len(found) >= 18, found
    missing = [c for c in found if c not in COUNTERPARTS and c not in NOT_YET]
    assert not missing, f"subcommands without a Python counterpart: {missing}"
    for command, name in COUNTERPARTS.items():
        assert command in found, f"{command}: no such subcommand any more"
        assert callable(resolve(name)), f"{command}: pickplan.{name} is not callable"
    for command in NOT_YET:
        assert command in found


def test_check_robot_is_robot_check(src):
    from conftest import cli_json

    urdf = str(src / "data/robots/panda/panda.urdf")
    srdf = str(src / "data/robots/panda/panda.srdf")
    r = pickplan.check_robot(urdf, srdf)
    assert r == cli_json(src, "robot", "check", urdf, "--srdf", srdf)
    assert r["robot"] == "panda" and r["dof"] >= 7
    with __import__("pytest").raises(pickplan.InputError):
        pickplan.check_robot(str(src / "data/robots/none.urdf"))


def test_bench_motion_is_bench_motion(src, panda, tmp_path):
    from conftest import cli_json

    problems = tmp_path / "problems" / "table_panda"
    problems.mkdir(parents=True)
    for i in ("0001", "0002"):
        (problems / f"scene{i}.yaml").write_text((src / "data/scenes/panda_table.yaml").read_text())
        (problems / f"request{i}.yaml").write_text((src / "data/scenes/panda_table_request.yaml").read_text())
    r = pickplan.bench_motion(panda, str(tmp_path / "problems"), seed=3, per_problem=True)
    assert r["overall"]["problems"] == 2 and r["overall"]["solved"] == 2
    assert [p["status"] for p in r["problems"]] == ["solved", "solved"]
    c = cli_json(src, "bench", "motion", "--robot", str(src / "data/robots/panda/panda.urdf"), "--srdf",
                 str(src / "data/robots/panda/panda.srdf"), "--problems", str(tmp_path / "problems"),
                 "--seed", "3", "--per-problem")
    assert set(c) >= set(r) - {"sphere_model", "model_setup_s"}
    assert [p["path_length_after"] for p in r["problems"]] == [p["path_length_after"] for p in c["problems"]]


def test_bench_pick_is_bench_pick(src):
    from conftest import cli_json

    scenario = str(src / "data/scenarios/panda_table_pick.yaml")
    r = pickplan.bench_pick(scenario, runs=1, budget_s=10, seed=2, check_grasps=5)
    c = cli_json(src, "bench", "pick", scenario, "--runs", "1", "--budget", "10", "--seed", "2",
                 "--check-grasps", "5")
    assert set(r) == set(c)
    assert [(x["object"], x["successes"], x["runs"]) for x in r["cells"]] == \
        [(x["object"], x["successes"], x["runs"]) for x in c["cells"]]
    assert r["cells"][0]["successes"] == 1


def test_the_type_stub_declares_every_public_name():
    import ast

    stub = pathlib.Path(pickplan.__file__).with_name("_pickplan.pyi")
    assert stub.with_name("py.typed").exists()
    tree = ast.parse(stub.read_text())
    declared = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    missing = [n for n in pickplan.__all__ if n not in declared]
    assert not missing, f"not in {stub.name}: {missing}"
    funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    expected = {
        "load_mesh": ["path", "unit", "timeout_s"],
        "merge_databases": ["inputs", "out"],
        "check_robot": ["urdf", "srdf", "packages"],
    }
    for name, params in expected.items():
        assert [a.arg for a in funcs[name].args.args] == params, name
    robot = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Robot")
    assert {"fk", "jacobian", "ik", "dof"} <= {getattr(b, "name", getattr(getattr(b, "target", None), "id", None)) for b in robot.body}
