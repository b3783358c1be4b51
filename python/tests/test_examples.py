"""Every script in examples/python runs from the source folder and exits 0."""
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).resolve().parents[2] / "examples/python").glob("*.py"))


def test_every_capability_has_an_example():
    names = {p.stem for p in EXAMPLES}
    assert {"mesh", "hand", "grasp", "database", "collision", "motion", "pick", "view"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, src, tmp_path):
    # Examples read data/ from the source folder; what they write goes to tmp_path.
    args = {"view": [str(tmp_path)], "database": [str(tmp_path / "grasps.db")]}.get(script.stem, [])
    r = subprocess.run([sys.executable, str(script)] + args, cwd=src, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip(), "an example prints what it did"
