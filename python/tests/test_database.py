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


def _by_object(path):
    out = {}
    for g in pickplan.GraspDatabase(path).grasps():
        out.setdefault(g["object"], []).append((g["candidate_index"], g["epsilon"], g["pose"].tobytes()))
    return out


def test_sharded_build_and_merge_equal_the_cli_build(src, tmp_path):
    pickplan.save_mesh(pickplan.make_box([0.04, 0.03, 0.05]), str(tmp_path / "box.stl"))
    (tmp_path / "bracket.stl").write_bytes((src / "data/objects/bracket.stl").read_bytes())
    manifest = tmp_path / "parts.txt"
    manifest.write_text("bracket.stl mm\nbox.stl\nbracket.stl cm bracket_cm\n")
    franka = pickplan.Hand("franka_hand")
    shards, dealt = [], []
    for i in range(2):
        path = str(tmp_path / f"s{i}.db")
        r = pickplan.build_database(str(manifest), franka, "antipodal", path, n=8, seed=4, shard=f"{i}/2")
        assert r["shard"] == f"{i}/2" and r["problems"] == 0
        assert all(o["status"] == "planned" for o in r["objects"])
        dealt += [o["index"] for o in r["objects"]]
        shards.append(path)
    assert sorted(dealt) == [0, 1, 2]
    merged = str(tmp_path / "merged.db")
    m = pickplan.merge_databases(shards, merged)
    assert m["runs_added"] == 3 and m["runs_unfinished"] == 0
    one = str(tmp_path / "one.db")
    j = cli_json(src, "db", "build", "--manifest", str(manifest), "--hand", "franka_hand", "--planner",
                 "antipodal", "--n", "8", "--seed", "4", "--db", one)
    assert j["counts"] == {"planned": 3}
    assert _by_object(merged) == _by_object(one)
    assert pickplan.merge_databases(shards, merged)["runs_present"] == 3
    with pytest.raises(pickplan.InputError, match="shard 2/2: the shard index must be 0 ... 1"):
        pickplan.build_database(str(manifest), franka, "antipodal", one, shard="2/2")
    with pytest.raises(pickplan.InputError, match="is both an input and the output"):
        pickplan.merge_databases([merged], merged)


def test_reads_the_acronym_file_the_cli_exports(src, tmp_path):
    db_path = str(tmp_path / "g.db")
    cli_json(src, "grasps", "plan", str(src / "data/objects/bracket.stl"), "--hand", "franka_hand",
             "--planner", "antipodal", "--n", "5", "--seed", "2", "--db", db_path)
    out = str(tmp_path / "g.h5")
    assert cli_json(src, "grasps", "export", "--db", db_path, "--format", "acronym", "--out", out)["count"] == 5
    f = pickplan.read_acronym(out)
    assert f["transforms"].shape == (5, 4, 4) and f["gripper"] == "franka_hand"
    stored = pickplan.GraspDatabase(db_path).grasps()
    assert list(f["ids"]) == [g["id"] for g in stored]
    for T, tcp, g in zip(f["transforms"], f["tcp_transforms"], stored):
        assert np.allclose(tcp, g["pose"], atol=1e-12)
        assert np.allclose(np.linalg.inv(T) @ tcp, pickplan.Hand("franka_hand").tcp, atol=1e-12)
    with pytest.raises(pickplan.InputError, match="not an HDF5 file"):
        (tmp_path / "x.h5").write_text("text")
        pickplan.read_acronym(str(tmp_path / "x.h5"))
