"""Catalogue, tetra mesh generator, textures and ground-truth geometry (no Bullet)."""

import math
import os

import numpy as np
import pytest

from visgrasp_sim import catalogue as cat
from visgrasp_sim import groundtruth as gtm
from visgrasp_sim import tetmesh, textures


@pytest.fixture(scope="module")
def catalogue():
    return cat.load_catalogue()


def test_catalogue_has_required_objects(catalogue):
    for name in ("bottle", "can", "lettuce", "mozzarella", "croissant", "paper_towel_roll"):
        assert name in catalogue.names
    assert not catalogue.get("bottle").soft and catalogue.get("mozzarella").soft
    for name in catalogue.names:
        spec = catalogue.get(name)
        assert spec.extents()[1] < 0.075, f"{name} does not fit the open hand"


def test_soft_objects_have_a_damage_limit(catalogue):
    for name in catalogue.names:
        spec = catalogue.get(name)
        assert (0.0 < spec.damage_squeeze < 1.0) if spec.soft else spec.damage_squeeze == 0.0
    entry = {"kind": "soft", "shape": "ellipsoid", "semi_axes": [0.03] * 3, "cells": 4}
    entry.update(mass=0.1, friction=1.0, youngs_modulus=5e4)
    for bad in (-0.1, 1.0, math.nan):
        with pytest.raises(ValueError, match="damage_squeeze"):
            cat.Catalogue({"objects": {"ball": dict(entry, damage_squeeze=bad)}})


def test_jitter_is_seeded_and_bounded(catalogue):
    jitter = cat.Jitter(pose=0.5, size=0.1, friction=0.2, stiffness=0.3)
    a = catalogue.get("mozzarella", 7, jitter)
    b = catalogue.get("mozzarella", 7, jitter)
    c = catalogue.get("mozzarella", 8, jitter)
    assert a == b and a != c
    base = catalogue.get("mozzarella")
    assert 0.9 <= a.scale <= 1.1
    assert abs(a.friction / base.friction - 1) <= 0.2
    assert abs(a.youngs_modulus / base.youngs_modulus - 1) <= 0.3
    assert max(abs(v) for v in a.offset_xy) <= 0.01
    with pytest.raises(ValueError):
        catalogue.get("bottle", 0, cat.Jitter(size=2.0))
    with pytest.raises(KeyError):
        catalogue.get("anvil")


def test_neohookean_mapping(catalogue):
    mapping = catalogue.mapping
    mu_ref, lam_ref, _ = cat.neohookean_parameters(50000.0, 1 / 3, mapping)
    assert mu_ref == pytest.approx(2000.0) and lam_ref == pytest.approx(4000.0)
    mus = [cat.neohookean_parameters(e, 0.3, mapping)[0] for e in (1e4, 3e4, 1e5, 3e5)]
    assert mus == sorted(mus)  # stiffness order preserved
    low, high = mapping["mu_range"]
    assert cat.neohookean_parameters(1.0, 0.3, mapping)[0] == low
    assert cat.neohookean_parameters(1e12, 0.3, mapping)[0] == high
    _, lam, _ = cat.neohookean_parameters(5e4, 0.499, mapping)
    assert math.isfinite(lam) and lam <= 4.0 * high  # nu capped at 0.4
    for bad in ((0.0, 0.3), (math.nan, 0.3), (5e4, 0.5), (5e4, -0.1)):
        with pytest.raises(ValueError):
            cat.neohookean_parameters(*bad, mapping)


@pytest.mark.parametrize(
    "mesh",
    [
        tetmesh.ellipsoid((0.03, 0.03, 0.027), 4),
        tetmesh.ellipsoid((0.03, 0.03, 0.027), (4, 4, 3)),
        tetmesh.croissant(0.1, 0.05, 0.035, 3, 0.5),
        tetmesh.tube(0.034, 0.018, 0.09, 12, 2, 3),
    ],
)
def test_tet_meshes_valid_and_closed(mesh):
    vol = mesh.volumes()
    assert np.all(vol > 0) and vol.min() > 0.02 * vol.mean()
    assert 60 <= len(mesh.nodes) <= 160  # ~100-node FEM (cost)
    faces = mesh.boundary_faces()
    edges = {}
    for f in faces:
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            edges[(a, b)] = edges.get((a, b), 0) + 1
    # Closed, consistently oriented surface: every directed edge once, its reverse once.
    assert all(count == 1 and edges.get((b, a)) == 1 for (a, b), count in edges.items())
    # Outward normals: the divergence theorem gives the volume.
    tri = mesh.nodes[faces]
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0
    assert volume == pytest.approx(vol.sum(), rel=1e-9)


@pytest.mark.parametrize("axis,cells", [(0, 4), (1, 4), (2, 4), (0, (4, 4, 3)), (1, (4, 4, 3))])
def test_ellipsoid_mesh_is_mirror_symmetric(axis, cells):
    # A mesh split the same way in every cell leans along the split diagonal: Bullet then let a
    # soft ball resting on the table drift about 1 mm/s along it.
    mesh = tetmesh.ellipsoid((0.03, 0.03, 0.027), cells)
    mirrored = mesh.nodes.copy()
    mirrored[:, axis] *= -1
    dist = np.linalg.norm(mirrored[:, None] - mesh.nodes[None], axis=2)
    image = dist.argmin(axis=1)
    assert np.all(dist.min(axis=1) < 1e-12)
    tets = {tuple(sorted(t)) for t in mesh.tets}
    assert {tuple(sorted(image[t])) for t in mesh.tets} == tets


def test_odd_cells_across_a_mirror_axis_are_refused():
    # An odd count leaves a middle cell that cannot mirror itself (a 3-cell ball crept 3.9 mm in
    # 1.5 s on the table, the 4-cell one 0.002 mm).
    for bad in (3, (4, 3, 4), (5, 4, 4)):
        with pytest.raises(ValueError, match="must be even"):
            tetmesh.ellipsoid((0.03, 0.03, 0.03), bad)
    with pytest.raises(ValueError, match="must be even"):
        tetmesh.croissant(0.1, 0.05, 0.035, (5, 3, 3))
    for bad in (1, (4, 4), (4, 4, 1), "four", (4, None, 4)):
        with pytest.raises(ValueError, match="cells"):
            tetmesh.ellipsoid((0.03, 0.03, 0.03), bad)
    entry = {"kind": "soft", "shape": "ellipsoid", "semi_axes": [0.03] * 3, "cells": [4, 3, 4]}
    entry.update(mass=0.1, friction=1.0, youngs_modulus=5e4, damage_squeeze=0.4)
    with pytest.raises(ValueError, match="object ball: ellipsoid cells along xy must be even"):
        cat.Catalogue({"objects": {"ball": entry}})


def test_tube_is_hollow():
    mesh = tetmesh.tube(0.034, 0.018, 0.09)
    radius = np.hypot(mesh.nodes[:, 0], mesh.nodes[:, 1])
    assert radius.min() == pytest.approx(0.018) and radius.max() == pytest.approx(0.034)


def test_vtk_and_obj_files(tmp_path):
    mesh = tetmesh.ellipsoid((0.03, 0.03, 0.03), (4, 4, 3))
    path = tmp_path / "m.vtk"
    tetmesh.write_vtk(mesh, str(path))
    lines = path.read_text().splitlines()
    n = int(lines[4].split()[1])
    assert n == len(mesh.nodes)
    nodes = np.array([[float(v) for v in line.split()] for line in lines[5 : 5 + n]])
    np.testing.assert_allclose(nodes, mesh.nodes, atol=1e-7)
    assert lines[5 + n].startswith(f"CELLS {len(mesh.tets)}")
    assets = cat.build_assets(cat.load_catalogue().get("croissant"), str(tmp_path / "a"))
    assert os.path.getsize(assets.visual_obj) > 0 and os.path.getsize(assets.vtk) > 0
    assert len(assets.surface_nodes) == 24 and len(set(assets.surface_nodes.tolist())) == 24
    with pytest.raises(ValueError):
        tetmesh.tube(0.02, 0.03, 0.1)


def test_textures_and_png(tmp_path):
    for pattern in textures.PATTERNS:
        image = textures.make_texture({"pattern": pattern, "seed": 1}, 64)
        assert image.shape == (64, 64, 3) and image.dtype == np.uint8
        assert image.std() > 5  # features for a tracker
    path = tmp_path / "t.png"
    textures.write_png(str(path), image)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError):
        textures.make_texture({"pattern": "plaid"})


def test_procrustes_and_scaling():
    rng = np.random.default_rng(0)
    g0 = rng.normal(size=(8, 2))
    angle = 0.7
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    moved = 0.5 * g0 @ rot.T + [3.0, -2.0]
    assert gtm.procrustes_dissimilarity(g0, moved) == pytest.approx(0.0, abs=1e-9)
    assert gtm.scaling_factor(g0, moved) == pytest.approx(0.5)
    squeezed = [gtm.procrustes_dissimilarity(g0, g0 * [1.0, s]) for s in (0.95, 0.9, 0.8, 0.7)]
    assert squeezed == sorted(squeezed) and squeezed[0] > 0
    for bad in (g0[:2], np.full((8, 2), np.nan), np.zeros((8, 2))):
        with pytest.raises(ValueError):
            gtm.procrustes_dissimilarity(bad, bad)


def test_pinhole_matches_pybullet_projection():
    import pybullet

    cam = gtm.PinholeCamera(320, 240, 58.0, 0.01, 1.5)
    expected = pybullet.computeProjectionMatrixFOV(58.0, 320 / 240, 0.01, 1.5)
    np.testing.assert_allclose(cam.projection_matrix(), expected, rtol=1e-6)
    pixels, inside = cam.project(np.array([[0.0, 0.0, 0.3], [0.0, 0.0, -0.3]]))
    np.testing.assert_allclose(pixels[0], [159.5, 119.5])
    assert inside.tolist() == [True, False]
    q = gtm.matrix_to_quat(gtm.quat_to_matrix([0.2, -0.3, 0.4, 0.8]))
    np.testing.assert_allclose(
        np.abs(q),
        np.abs(np.array([0.2, -0.3, 0.4, 0.8]) / np.linalg.norm([0.2, -0.3, 0.4, 0.8])),
        atol=1e-12,
    )
