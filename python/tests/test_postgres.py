"""The grasp database on a PostgreSQL server from Python: a server of its own on loopback (as
the C++ tests start it), the same grasps as a SQLite file, sharded builds writing one database."""
import glob
import os
import pathlib
import pwd
import shutil
import socket
import subprocess
import tempfile

import pytest

import pickplan
from test_database import _by_object


def _fail_or_skip(why):
    if os.environ.get("CI") == "true":
        pytest.fail("CI=true but no PostgreSQL server could be started: " + why)
    pytest.skip("no PostgreSQL server: " + why)


@pytest.fixture
def postgres():
    """Yields a function name -> URL of a new database on a fresh server."""
    # Not under pytest's tmp_path: its parents are private to this user, and the server may
    # have to run as another one.
    tmp_path = pathlib.Path(tempfile.mkdtemp(prefix="pickplan-pg-"))
    bins = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if not bins:
        _fail_or_skip("no /usr/lib/postgresql/*/bin/initdb (apt-get install postgresql)")
    bin_dir = os.path.dirname(bins[-1])
    run_as = []
    if os.geteuid() == 0:
        try:
            pw = pwd.getpwnam("postgres")
        except KeyError:
            _fail_or_skip("running as root and there is no postgres user")
        run_as = ["runuser", "-u", "postgres", "--"]
        os.chown(tmp_path, pw.pw_uid, pw.pw_gid)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    data = str(tmp_path / "data")
    r = subprocess.run(run_as + [bin_dir + "/initdb", "-D", data, "-U", "pickplan", "--auth=trust",
                                 "-E", "UTF8", "--no-sync", "--no-instructions"], capture_output=True, text=True)
    if r.returncode != 0:
        _fail_or_skip("initdb failed: " + r.stderr)
    opts = f"-c listen_addresses=127.0.0.1 -p {port} -k {tmp_path} -c fsync=off"
    r = subprocess.run(run_as + [bin_dir + "/pg_ctl", "-D", data, "-l", str(tmp_path / "log"), "-w", "-o", opts,
                                 "start"], capture_output=True, text=True)
    if r.returncode != 0:
        _fail_or_skip("pg_ctl start failed: " + r.stdout + r.stderr)

    def database(name):
        subprocess.run([bin_dir + "/createdb", "-h", "127.0.0.1", "-p", str(port), "-U", "pickplan", name],
                       check=True)
        return f"postgresql://pickplan@127.0.0.1:{port}/{name}"

    try:
        yield database
    finally:
        subprocess.run(run_as + [bin_dir + "/pg_ctl", "-D", data, "-m", "immediate", "-w", "stop"],
                       capture_output=True)
        shutil.rmtree(tmp_path, ignore_errors=True)


def _plain(x):
    """x with arrays as lists and without what differs between databases (ids)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items() if k not in ("id", "run", "run_id", "object_id", "hand_id")}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x.tolist() if hasattr(x, "tolist") else x


def test_planned_and_built_into_postgres_equal_a_sqlite_file(postgres, src, tmp_path):
    url = postgres("grasps")
    bracket = str(src / "data/objects/bracket.stl")
    franka = pickplan.Hand("franka_hand")
    mesh, _ = pickplan.load_mesh(bracket, unit="mm")
    for db in (str(tmp_path / "g.db"), url):
        r = pickplan.plan_grasps(mesh, franka, "antipodal", n=6, seed=3, db=db, object_name="bracket", unit="mm")
        assert r["run_state"] == "new"
    a, b = pickplan.GraspDatabase(str(tmp_path / "g.db")), pickplan.GraspDatabase(url)
    assert b.integrity_check() == "ok"
    assert _plain(b.grasps()) == _plain(a.grasps()) and len(a.grasps()) == 6
    # Two shards writing one PostgreSQL database equal one process into a file.
    pickplan.save_mesh(pickplan.make_box([0.04, 0.03, 0.05]), str(tmp_path / "box.stl"))
    (tmp_path / "bracket.stl").write_bytes((src / "data/objects/bracket.stl").read_bytes())
    manifest = tmp_path / "parts.txt"
    manifest.write_text("bracket.stl mm\nbox.stl\nbracket.stl cm bracket_cm\n")
    shared = postgres("shared")
    for i in range(2):
        r = pickplan.build_database(str(manifest), franka, "antipodal", shared, n=8, seed=4, shard=f"{i}/2")
        assert r["problems"] == 0
    one = str(tmp_path / "one.db")
    pickplan.build_database(str(manifest), franka, "antipodal", one, n=8, seed=4)
    assert _by_object(shared) == _by_object(one)
    copy = str(tmp_path / "copy.db")
    assert pickplan.merge_databases([shared], copy)["runs_added"] == 3
    assert _by_object(copy) == _by_object(one)
    with pytest.raises(pickplan.InputError, match="cannot connect to the PostgreSQL server"):
        pickplan.GraspDatabase("postgresql://pickplan@127.0.0.1:1/none")
