"""grasps export from Python: the same library code as the CLI, so the same bytes."""
import os
import pathlib
import subprocess

import pytest

import pickplan
from conftest import cli_json


def cli(*args):
    exe = pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "apps/pickplan/pickplan"
    return subprocess.run([str(exe), *args], check=True, capture_output=True, text=True)


@pytest.fixture(scope="module")
def planned(src, tmp_path_factory):
    """A database the CLI planned: 3 bracket grasps of the Franka hand, 3 of the (unmounted) Robotiq."""
    db = str(tmp_path_factory.mktemp("export") / "g.db")
    bracket = str(src / "data/objects/bracket.stl")
    for hand in ("franka_hand", "robotiq_2f85"):
        cli_json(src, "grasps", "plan", bracket, "--hand", hand, "--planner", "antipodal", "--n", "3",
                 "--seed", "2", "--db", db)
    return db


def test_json_export_is_the_clis_byte_for_byte(planned, tmp_path):
    printed = cli("grasps", "export", "--db", planned, "--hand", "franka_hand").stdout
    r = pickplan.export_grasps(planned, hand="franka_hand")
    assert r["text"] == printed and r["count"] == 3 and r["files"] == [] and r["warnings"] == []
    flags = ["--hand", "franka_hand", "--object-name", "part", "--approach-distance", "0.2",
             "--min-distance", "0.01", "--max-contact-force", "30", "--limit", "2"]
    cli("grasps", "export", "--db", planned, *flags, "--out", str(tmp_path / "cli.json"))
    r = pickplan.export_grasps(pickplan.GraspDatabase(planned), hand="franka_hand", object_name="part",
                               approach_distance=0.2, min_distance=0.01, max_contact_force=30, limit=2,
                               out=str(tmp_path / "py.json"))
    assert r["count"] == 2 and r["files"] == [str(tmp_path / "py.json")]
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert r["text"].encode() == (tmp_path / "py.json").read_bytes()
    assert '"frame_id": "part"' in r["text"] and '"desired_distance": 0.2' in r["text"]


def test_an_unmounted_hand_is_a_warning_as_in_the_cli(planned):
    err = cli("grasps", "export", "--db", planned, "--hand", "robotiq_2f85").stderr
    r = pickplan.export_grasps(planned, hand="robotiq_2f85")
    assert len(r["warnings"]) == 1 and "has no mount" in r["warnings"][0]
    assert err == "warning: " + r["warnings"][0] + "\n"


def test_acronym_and_graspit_files_are_the_clis(planned, tmp_path):
    cli("grasps", "export", "--db", planned, "--hand", "franka_hand", "--format", "acronym", "--out",
        str(tmp_path / "cli.h5"))
    r = pickplan.export_grasps(planned, format="acronym", hand="franka_hand", out=str(tmp_path / "py.h5"))
    assert r["count"] == 3 and r["text"] is None
    assert (tmp_path / "py.h5").read_bytes() == (tmp_path / "cli.h5").read_bytes()
    f = pickplan.read_acronym(str(tmp_path / "py.h5"))
    assert list(f["ids"]) == [g["id"] for g in pickplan.GraspDatabase(planned).grasps(hand="franka_hand")]
    cli("grasps", "export", "--db", planned, "--format", "graspit", "--out", str(tmp_path / "cli"))
    r = pickplan.export_grasps(planned, format="graspit", out=str(tmp_path / "py"))
    assert r["count"] == 6 and len(r["files"]) == 6
    names = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert names == sorted(pathlib.Path(p).name for p in r["files"])
    for n in names:
        assert (tmp_path / "py" / n).read_bytes() == (tmp_path / "cli" / n).read_bytes()


def test_nothing_matches_nothing_written(planned, tmp_path):
    r = pickplan.export_grasps(planned, format="graspit", object="no-such-object", out=str(tmp_path / "w"))
    assert r["count"] == 0 and r["files"] == [] and r["text"] is None
    assert not (tmp_path / "w").exists()


def test_bad_settings_name_the_argument(planned, tmp_path):
    with pytest.raises(pickplan.InputError, match=r"format='acronym' writes an HDF5 file: give out='FILE.h5'"):
        pickplan.export_grasps(planned, format="acronym")
    with pytest.raises(pickplan.InputError, match=r"format='xml': use json"):
        pickplan.export_grasps(planned, format="xml")
    with pytest.raises(pickplan.InputError, match="approach_distance / min_distance: need 0 <= min_distance"):
        pickplan.export_grasps(planned, approach_distance=0.01, min_distance=0.05)
    with pytest.raises(pickplan.InputError, match="is the database being exported"):
        pickplan.export_grasps(planned, out=planned)
    with pytest.raises(pickplan.InputError, match="SQLite's wal file"):
        pickplan.export_grasps(planned, format="acronym", out=planned + "-wal")
    with pytest.raises(pickplan.InputError, match=r"format='acronym': the selection holds 1 objects and 2 hands"):
        pickplan.export_grasps(planned, format="acronym", out=str(tmp_path / "x.h5"))
    (tmp_path / "file").write_text("")
    with pytest.raises(pickplan.InputError, match="is a file; format='graspit' writes into a folder"):
        pickplan.export_grasps(planned, format="graspit", out=str(tmp_path / "file"))
    with pytest.raises(ValueError, match="out: give a path, or None"):
        pickplan.export_grasps(planned, out="")
    with pytest.raises(TypeError, match="format: str"):
        pickplan.export_grasps(planned, format=3)
    with pytest.raises(TypeError, match="db: pickplan._pickplan.GraspDatabase"):
        pickplan.export_grasps(3)
    with pytest.raises(pickplan.InputError):
        pickplan.export_grasps(str(tmp_path / "missing.db"))
    assert not (tmp_path / "missing.db").exists()


def test_plan_grasps_stores_the_run_the_cli_stores(src, tmp_path):
    bracket = str(src / "data/objects/bracket.stl")
    c = cli_json(src, "grasps", "plan", bracket, "--hand", "franka_hand", "--planner", "antipodal",
                 "--n", "4", "--seed", "3", "--budget", "10", "--db", str(tmp_path / "cli.db"))
    (obj,) = pickplan.GraspDatabase(str(tmp_path / "cli.db")).objects()
    mesh, _ = pickplan.load_mesh(bracket, unit=obj["unit"])
    franka = pickplan.Hand("franka_hand")
    db = str(tmp_path / "py.db")
    r = pickplan.plan_grasps(mesh, franka, "antipodal", n=4, seed=3, budget_s=10, db=db,
                             object_name="bracket", source_path=bracket, unit=obj["unit"])
    assert r["run_state"] == "new" and r["db"] == db and r["run_id"] == 1
    assert r["distinct_fc"] == c["distinct_fc"] and len(r["grasps"]) == len(c["grasps"])
    stored = pickplan.GraspDatabase(db)
    assert stored.objects()[0]["hash"] == obj["hash"] and stored.runs()[0]["settings"] == \
        pickplan.GraspDatabase(str(tmp_path / "cli.db")).runs()[0]["settings"]

    def grasps(path):
        return [(g["candidate_index"], g["epsilon"], g["pose"].tobytes()) for g in pickplan.GraspDatabase(path).grasps()]

    assert grasps(db) == grasps(str(tmp_path / "cli.db"))
    # The same run again, from either side: found finished, not planned again.
    again = pickplan.plan_grasps(mesh, franka, "antipodal", n=4, seed=3, budget_s=10, db=db,
                                 object_name="bracket", source_path=bracket, unit=obj["unit"])
    assert again["run_state"] == "finished" and again["run_id"] == 1
    assert again["grasp_ids"] == [g["id"] for g in again["grasps"]] and len(again["grasps"]) == 4
    assert cli_json(src, "grasps", "plan", bracket, "--hand", "franka_hand", "--planner", "antipodal", "--n", "4",
                    "--seed", "3", "--budget", "10", "--db", db)["run_state"] == "finished"
    # Its export is the CLI database's export.
    cli_text = cli("grasps", "export", "--db", str(tmp_path / "cli.db"), "--format", "acronym", "--out",
                   str(tmp_path / "cli.h5"))
    assert cli_text.returncode == 0
    pickplan.export_grasps(db, format="acronym", out=str(tmp_path / "py.h5"))
    assert pickplan.read_acronym(str(tmp_path / "py.h5"))["object_scale"] == \
        pickplan.read_acronym(str(tmp_path / "cli.h5"))["object_scale"]
    with pytest.raises(ValueError, match="unit: 'auto'"):
        pickplan.plan_grasps(mesh, franka, "antipodal", db=db, unit="auto")
    with pytest.raises(ValueError, match="object_name"):
        pickplan.plan_grasps(mesh, franka, "antipodal", db=db, object_name="")
