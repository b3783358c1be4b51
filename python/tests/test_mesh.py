"""Meshes from Python: the same numbers as the CLI, arrays checked, errors with the CLI's messages."""
import math

import numpy as np
import pytest

import pickplan
from conftest import cli_json

TETRA_V = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
TETRA_F = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]


def test_bracket_info_matches_the_cli(src):
    path = str(src / "data/objects/bracket.stl")
    mesh, load = pickplan.load_mesh(path)
    info = pickplan.mesh_info(mesh)
    cli = cli_json(src, "mesh", "info", path)
    assert load["format"] == cli["format"] and load["unit"] == cli["unit"]
    for key in ("triangles", "watertight", "solid", "boundary_edges", "components"):
        assert info[key] == cli[key], key
    assert info["volume_m3"] == pytest.approx(cli["volume_m3"], rel=1e-12)
    # The L-bracket: legs 40 and 30 mm, 4 mm thick, 20 mm wide.
    assert info["volume_m3"] == pytest.approx((40 * 4 + 26 * 4) * 20 * 1e-9, rel=1e-9)
    assert mesh.vertices.shape == (mesh.num_vertices, 3)
    assert mesh.faces.shape == (mesh.num_triangles, 3)


def test_mesh_from_arrays_round_trips_and_is_validated():
    m = pickplan.Mesh(np.array(TETRA_V, dtype=np.float32), np.array(TETRA_F, dtype=np.int16))
    assert np.array_equal(m.vertices, np.array(TETRA_V, dtype=float))
    assert np.array_equal(m.faces, np.array(TETRA_F))
    info = pickplan.mesh_info(m)
    assert info["watertight"] and info["solid"]
    assert info["volume_m3"] == pytest.approx(1 / 6)
    inward = pickplan.Mesh(TETRA_V, [f[::-1] for f in TETRA_F])
    assert pickplan.mesh_info(inward)["volume_m3"] == pytest.approx(1 / 6)  # |V|, issue reported
    assert pickplan.mesh_info(inward)["inward_components"] == 1
    opened = pickplan.Mesh(TETRA_V, TETRA_F[:3])
    assert pickplan.mesh_info(opened)["volume_m3"] is None


def test_repair_orients_an_inward_mesh():
    inward = pickplan.Mesh(TETRA_V, [f[::-1] for f in TETRA_F])
    fixed, changes = pickplan.repair_mesh(inward)
    assert pickplan.mesh_info(fixed)["inward_components"] == 0
    assert changes


def test_bad_arrays_name_the_argument():
    with pytest.raises(ValueError, match="vertices: expected shape"):
        pickplan.Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    with pytest.raises(ValueError, match="faces: expected an integer array"):
        pickplan.Mesh(TETRA_V, [[0, 1]])
    with pytest.raises(ValueError, match=r"faces\[0\]\[2\] = 9: not a vertex index"):
        pickplan.Mesh(TETRA_V, [[0, 1, 9]])
    with pytest.raises(ValueError, match="vertices: expected an array of numbers"):
        pickplan.Mesh([["a", "b", "c"]], [[0, 0, 0]])


def test_bad_files_raise_input_error_with_the_cli_message(tmp_path):
    with pytest.raises(pickplan.InputError, match="nothing.stl"):
        pickplan.load_mesh(str(tmp_path / "nothing.stl"))
    (tmp_path / "x.stl").write_text("solid x\nfacet normal 0 0 1\n")
    with pytest.raises(ValueError):
        pickplan.load_mesh(str(tmp_path / "x.stl"))
    with pytest.raises(pickplan.InputError, match="unknown length unit"):
        pickplan.load_mesh(str(tmp_path / "x.stl"), unit="furlong")


def test_samples_lie_on_the_surface_and_repeat_with_the_seed(src):
    mesh, _ = pickplan.load_mesh(str(src / "data/objects/bracket.stl"))
    p, n, tri = pickplan.sample_surface(mesh, 500, seed=7)
    p2, _, _ = pickplan.sample_surface(mesh, 500, seed=7)
    assert p.shape == (500, 3) and n.shape == (500, 3) and tri.shape == (500,)
    assert np.array_equal(p, p2)
    assert np.allclose(np.linalg.norm(n, axis=1), 1)
    v, f = mesh.vertices, mesh.faces
    # Each point on the plane of its triangle.
    a = v[f[tri, 0]]
    assert np.max(np.abs(np.einsum("ij,ij->i", p - a, n))) < 1e-12
    # A ray back along the normal from just outside hits the surface at that point.
    t, hit = pickplan.RayCaster(mesh).intersect(p + 1e-4 * n, -n)
    assert np.all(hit >= 0)
    assert np.allclose(t, 1e-4, atol=1e-6)


def test_ray_caster_known_answers():
    box_v = [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    # The unit cube (vertex index = 4x + 2y + z), outward faces.
    box_f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    cube = pickplan.Mesh(box_v, box_f)
    assert pickplan.mesh_info(cube)["solid"]
    rc = pickplan.RayCaster(cube)
    t, tri = rc.intersect([[0.5, 0.5, 3], [5, 5, 5]], [[0, 0, -1], [0, 0, 1]])
    assert t[0] == pytest.approx(2) and tri[0] >= 0
    assert math.isinf(t[1]) and tri[1] == -1
    with pytest.raises(ValueError, match="origins and directions"):
        rc.intersect([[0, 0, 0]], [[0, 0, 1], [0, 0, 1]])


def test_generated_shapes_match_the_cli_and_save(src, tmp_path):
    bracket = pickplan.make_demo_bracket()
    shipped, _ = pickplan.load_mesh(str(src / "data/objects/bracket.stl"))
    assert pickplan.mesh_info(bracket)["volume_m3"] == pytest.approx(pickplan.mesh_info(shipped)["volume_m3"], rel=1e-12)
    box = pickplan.make_box([0.1, 0.06, 0.04])
    assert pickplan.mesh_info(box)["volume_m3"] == pytest.approx(0.1 * 0.06 * 0.04, rel=1e-12)
    assert pickplan.mesh_info(pickplan.make_cylinder(0.03, 0.1))["solid"]
    assert pickplan.mesh_info(pickplan.make_sphere(0.05))["volume_m3"] == pytest.approx(4 / 3 * math.pi * 0.05 ** 3, rel=0.01)
    assert pickplan.mesh_info(pickplan.make_torus(0.05, 0.01))["solid"]
    out = tmp_path / "box.stl"
    pickplan.save_mesh(box, str(out), unit="mm")
    back, load = pickplan.load_mesh(str(out), unit="mm")
    assert pickplan.mesh_info(back)["volume_m3"] == pytest.approx(0.1 * 0.06 * 0.04, rel=1e-6)
    cli = tmp_path / "cli.stl"
    import subprocess, os, pathlib
    exe = pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "apps/pickplan/pickplan"
    subprocess.run([str(exe), "mesh", "generate", "box", str(cli), "--unit", "mm"], check=True, capture_output=True)
    assert cli.read_bytes()[80:] == out.read_bytes()[80:]  # the same triangles (headers differ)
