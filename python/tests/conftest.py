import json
import os
import pathlib
import subprocess

import pytest

SRC = pathlib.Path(os.environ.get("PICKPLAN_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture(scope="session")
def src():
    return SRC


@pytest.fixture(scope="session")
def panda(src):
    import pickplan

    return pickplan.Robot(str(src / "data/robots/panda/panda.urdf"), str(src / "data/robots/panda/panda.srdf"))


def cli_json(src, *args):
    """The CLI's --json output for the same work (the Python results must agree with it)."""
    exe = pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "apps/pickplan/pickplan"
    out = subprocess.run([str(exe), *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)
