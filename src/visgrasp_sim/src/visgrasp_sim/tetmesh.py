"""Tetrahedral meshes for Bullet soft bodies, generated here (no external mesher).

Every shape starts from a structured hexahedral grid whose cells are each split into six
tetrahedra around a cell diagonal (Kuhn subdivision), mirrored in every other cell along each axis:
neighbouring cells, mirror images of each other, split their shared face the same way, so the mesh
is conforming, and it has no preferred diagonal (a soft ball does not drift along one). That needs
an even number of cells along each mirror axis of the shape (an odd count leaves a middle cell
that cannot mirror itself), which `ellipsoid` (x, y) and `croissant` (x) enforce. The grid is
then mapped onto the shape:

* `ellipsoid(semi_axes, cells)`: cube [-1, 1]^3 mapped radially onto the unit ball, then scaled.
* `croissant(length, width, height, cells, bend)`: an elongated ellipsoid, tapered towards its
  tips and bent around the vertical axis.
* `tube(outer_radius, inner_radius, height, n_theta, n_radial, n_z)`: a hollow cylinder, periodic
  in angle (a paper towel roll).

`TetMesh` holds nodes (N x 3, metres, object frame, z up, centred on the bounding-box centre with
the base at z = -height/2) and tets (M x 4, positively oriented). `write_vtk` writes the legacy
ASCII VTK file Bullet's loadSoftBody reads as simFileName; `write_obj` writes the boundary
surface with box-projected texture coordinates as the textured render mesh.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from visgrasp_sim.fileio import atomic_write

# The six tetrahedra of a unit cube around its 0-7 diagonal, corners indexed by bits (x, y, z).
_KUHN_TETS = np.array(
    [[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]]
)


@dataclass
class TetMesh:
    nodes: np.ndarray  # (N, 3) float64
    tets: np.ndarray  # (M, 4) int

    def volumes(self) -> np.ndarray:
        a, b, c, d = (self.nodes[self.tets[:, i]] for i in range(4))
        return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0

    def boundary_faces(self) -> np.ndarray:
        """Triangles (K, 3) on the surface, ordered so their normals point outwards."""
        faces = []
        for tet in self.tets:
            a, b, c, d = tet
            # Faces opposite each vertex, wound outward for a positively oriented tet.
            faces += [(b, c, d), (a, d, c), (a, b, d), (a, c, b)]
        faces = np.array(faces)
        keys = np.sort(faces, axis=1)
        _, index, counts = np.unique(keys, axis=0, return_index=True, return_counts=True)
        return faces[index[counts == 1]]

    def surface_nodes(self) -> np.ndarray:
        return np.unique(self.boundary_faces())

    def validate(self) -> None:
        if not np.all(np.isfinite(self.nodes)):
            raise ValueError("tet mesh has non-finite nodes")
        if len(self.tets) == 0 or np.min(self.volumes()) <= 0:
            raise ValueError("tet mesh has inverted or degenerate tetrahedra")


def _hex_grid(shape, periodic_axis=None):
    """Nodes (index grid) and Kuhn tets of a structured grid with `shape` cells per axis."""
    nx, ny, nz = shape
    px, py, pz = nx + 1, ny + 1, nz + 1
    if periodic_axis == 1:
        py = ny

    def node(i, j, k):
        return (i * py + (j % py)) * pz + k

    grid = np.stack(np.meshgrid(np.arange(px), np.arange(py), np.arange(pz), indexing="ij"), -1)
    tets = []
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                # Mirror the split in every other cell along each axis: the diagonals then
                # alternate and the mesh has the grid's mirror symmetry (no preferred direction).
                flip = (i & 1) | ((j & 1) << 1) | ((k & 1) << 2)
                corners = [
                    node(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))
                    for c in (b ^ flip for b in range(8))
                ]
                tets += [[corners[v] for v in t] for t in _KUHN_TETS]
    return grid.reshape(-1, 3).astype(float), np.array(tets, dtype=int)


def _oriented(nodes, tets) -> TetMesh:
    mesh = TetMesh(nodes, tets.copy())
    flip = mesh.volumes() < 0
    mesh.tets[flip] = mesh.tets[flip][:, [0, 2, 1, 3]]
    mesh.validate()
    return mesh


# Per shape: how an int `cells` n spreads over (x, y, z), and the axes the shape is mirror-symmetric
# about, where the cell count must be even (the croissant is bent in y).
CELL_RATIOS = {"ellipsoid": (1, 1, 1), "croissant": (2, 1, 1)}
MIRROR_AXES = {"ellipsoid": (0, 1), "croissant": (0,)}


def cell_counts(cells, shape_name) -> tuple:
    """(nx, ny, nz) from an int n (times the shape's ratios) or a 3-sequence."""
    try:
        if isinstance(cells, (int, np.integer)):
            shape = tuple(int(cells) * f for f in CELL_RATIOS[shape_name])
        else:
            shape = tuple(int(c) for c in cells)
    except (TypeError, ValueError):
        raise ValueError(f"cells must be an int or three ints, got {cells!r}") from None
    if len(shape) != 3 or min(shape) < 2:
        raise ValueError(f"cells must be >= 2 per axis, got {cells!r}")
    mirror_axes = MIRROR_AXES[shape_name]
    if any(shape[axis] % 2 for axis in mirror_axes):
        # A middle cell cannot be its own mirror image: the mesh then leans and Bullet lets the
        # object creep across the table untouched.
        axes = "".join("xyz"[axis] for axis in mirror_axes)
        raise ValueError(f"{shape_name} cells along {axes} must be even (mirror symmetry): {shape}")
    return shape


def ellipsoid(semi_axes, cells=4) -> TetMesh:
    """Ellipsoid with (a, b, c) semi-axes; `cells` per axis (int or (nx, ny, nz))."""
    shape = cell_counts(cells, "ellipsoid")
    idx, tets = _hex_grid(shape)
    ball = _cube_to_ball(idx / np.asarray(shape, float) * 2.0 - 1.0)
    return _oriented(ball * np.asarray(semi_axes, float), tets)


def _cube_to_ball(cube: np.ndarray) -> np.ndarray:
    """Map [-1, 1]^3 onto the unit ball shell by shell (area-balanced cube-to-sphere map)."""
    shell = np.max(np.abs(cube), axis=1, keepdims=True)
    q = np.divide(cube, shell, out=np.zeros_like(cube), where=shell > 0)
    x2, y2, z2 = q[:, 0] ** 2, q[:, 1] ** 2, q[:, 2] ** 2
    on_sphere = q * np.sqrt(
        np.column_stack(
            [
                1 - y2 / 2 - z2 / 2 + y2 * z2 / 3,
                1 - z2 / 2 - x2 / 2 + z2 * x2 / 3,
                1 - x2 / 2 - y2 / 2 + x2 * y2 / 3,
            ]
        )
    )
    return on_sphere * shell


def croissant(length: float, width: float, height: float, cells=3, bend: float = 0.6):
    """Tapered ellipsoid bent in the horizontal plane; `bend` = total bend angle / pi.

    `cells`: (along, across, up) counts, or an int n for (2n, n, n).
    """
    nx, ny, nz = cell_counts(cells, "croissant")
    idx, tets = _hex_grid((nx, ny, nz))
    u = idx[:, 0] / nx * 2.0 - 1.0
    cube = np.column_stack([u, idx[:, 1] / ny * 2 - 1, idx[:, 2] / nz * 2 - 1])
    square = cube[:, 1:]
    shell = np.max(np.abs(square), axis=1, keepdims=True)
    q = np.divide(square, shell, out=np.zeros_like(square), where=shell > 0)
    disk = q * np.sqrt(1 - q[:, ::-1] ** 2 / 2) * shell  # square-to-disk, shell by shell
    taper = 0.45 + 0.55 * np.sqrt(np.clip(1.0 - u**2, 0.0, 1.0))
    y = disk[:, 0] * taper * width / 2
    z = disk[:, 1] * taper * height / 2
    x = u * length / 2
    if bend > 0:
        bend_radius = length / (np.pi * bend)
        angle = x / bend_radius
        r = bend_radius - y
        x, y = r * np.sin(angle), bend_radius - r * np.cos(angle)
        y -= (y.max() + y.min()) / 2
    nodes = np.column_stack([x, y, z])
    return _oriented(nodes, tets)


def tube(
    outer_radius: float,
    inner_radius: float,
    height: float,
    n_theta: int = 12,
    n_radial: int = 2,
    n_z: int = 3,
) -> TetMesh:
    if not 0 < inner_radius < outer_radius:
        raise ValueError("tube needs 0 < inner_radius < outer_radius")
    idx, tets = _hex_grid((n_radial, n_theta, n_z), periodic_axis=1)
    r = inner_radius + idx[:, 0] / n_radial * (outer_radius - inner_radius)
    theta = idx[:, 1] / n_theta * 2 * np.pi
    z = idx[:, 2] / n_z * height - height / 2
    return _oriented(np.column_stack([r * np.cos(theta), r * np.sin(theta), z]), tets)


def write_vtk(mesh: TetMesh, path: str) -> None:
    """Legacy ASCII VTK unstructured grid of tetrahedra (cell type 10), written atomically."""
    lines = [
        "# vtk DataFile Version 2.0",
        "visgrasp_sim tetra mesh",
        "ASCII",
        "DATASET UNSTRUCTURED_GRID",
        f"POINTS {len(mesh.nodes)} double",
    ]
    lines += [f"{x:.7f} {y:.7f} {z:.7f}" for x, y, z in mesh.nodes]
    lines.append(f"CELLS {len(mesh.tets)} {5 * len(mesh.tets)}")
    lines += ["4 " + " ".join(str(int(v)) for v in t) for t in mesh.tets]
    lines.append(f"CELL_TYPES {len(mesh.tets)}")
    lines += ["10"] * len(mesh.tets)
    atomic_write(path, "\n".join(lines) + "\n")


def box_uv(points: np.ndarray, normal: np.ndarray, tile: float) -> np.ndarray:
    """Texture coordinates by projecting along the dominant normal axis (tile metres per 1.0)."""
    axis = int(np.argmax(np.abs(normal)))
    others = [a for a in range(3) if a != axis]
    return points[:, others] / tile + 0.5


def write_obj(
    vertices: np.ndarray,
    faces: np.ndarray,
    path: str,
    tile: float = 0.1,
    texture: str | None = None,
) -> None:
    """Surface mesh with per-corner box-projected UVs (and a material when texture is given)."""
    lines = []
    if texture:
        mtl_path = os.path.splitext(path)[0] + ".mtl"
        atomic_write(
            mtl_path, f"newmtl skin\nKa 1 1 1\nKd 1 1 1\nmap_Kd {os.path.basename(texture)}\n"
        )
        lines += [f"mtllib {os.path.basename(mtl_path)}", "usemtl skin"]
    lines += [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in vertices]
    uv_lines, face_lines = [], []
    for f in faces:
        tri = vertices[f]
        normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        uv = box_uv(tri, normal, tile)
        base = len(uv_lines)
        uv_lines += [f"vt {u:.6f} {v:.6f}" for u, v in uv]
        face_lines.append("f " + " ".join(f"{int(f[c]) + 1}/{base + c + 1}" for c in range(3)))
    atomic_write(path, "\n".join(lines + uv_lines + face_lines) + "\n")
