"""The grasp database from Python: what the CLI stored, read back with the CLI's numbers."""
import numpy as np
import pytest

import pickplan
from conftest import cli_json


def test_reads_what_the_cli_planned(src, tmp_path):
    db_path = str(tmp_path / "g.db")
    bracket = str(src / "data/objects/bracket.stl")
    plan = cli_json(src, "grasps", "plan", bracket, "--hand", "franka_hand", "--planner", "antipodal",
                    "--n", "5", "--seed", "1", "--db", db_path)
    db = pickplan.GraspDatabase(db_path)
    assert db.integrity_check() == "ok"
    (obj,) = db.objects()
    assert obj["name"] == "bracket" and obj["triangles"] == 20
    (run,) = db.runs()
    assert run["id"] == plan["run_id"] and run["planner"] == "antipodal" and run["seed"] == 1
    grasps = db.grasps(run=run["id"])
    assert len(grasps) == db.count_grasps() == len(plan["grasp_ids"] if "grasp_ids" in plan else plan["grasps"])
    shown = cli_json(src, "grasps", "show", str(grasps[0]["id"]), "--db", db_path)
    g = db.grasp(grasps[0]["id"])
    assert g["epsilon"] == pytest.approx(shown["epsilon"], rel=1e-12)
    assert [c["link"] for c in g["contacts"]] == [c["link"] for c in shown["contacts"]]
    assert g["pose"].shape == (4, 4)
    assert np.allclose(g["pose"][:3, 3], [shown["pose"]["position"][k] for k in "xyz"], atol=1e-12)
    assert all(x["force_closure"] for x in db.grasps(fc_only=True))
    assert db.grasps(object="no-such-object") == []
    with pytest.raises(KeyError):
        db.grasp(10 ** 9)


def test_refuses_what_is_not_a_database(tmp_path):
    (tmp_path / "x.db").write_text("not sqlite")
    with pytest.raises(pickplan.InputError):
        pickplan.GraspDatabase(str(tmp_path / "x.db"))
    with pytest.raises(pickplan.InputError):
        pickplan.GraspDatabase(str(tmp_path / "missing.db"))
    assert not (tmp_path / "missing.db").exists()
    with pytest.raises(ValueError, match="mode 'rw'"):
        pickplan.GraspDatabase(str(tmp_path / "x.db"), mode="rw")
