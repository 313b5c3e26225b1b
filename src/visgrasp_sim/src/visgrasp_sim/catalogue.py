"""Object catalogue: specs from config/objects.yaml, jitter, soft materials and generated assets.

* `load_catalogue(path=None) -> Catalogue` (default: the package's config/objects.yaml).
* `Catalogue.get(name, seed, jitter) -> ObjectSpec`: a copy with pose/size/friction/stiffness
  jitter drawn from `numpy.random.default_rng(seed)` (relative jitter, 0 = none; pose jitter 1.0 =
  +-2 cm in x/y and +-0.5 rad yaw).
* `neohookean_parameters(E, nu, mapping) -> (mu, lam, damping)`: maps a real Young's modulus and
  Poisson ratio to Bullet NeoHookean parameters. The physical Lame parameters of food (E ~ 1e4 -
  1e6 Pa) on a ~100-node mesh at 1/480 s are not stable in Bullet's deformable solver, so the
  shear modulus is compressed around a reference that was measured stable::

      mu  = clamp(reference_mu * (E / reference_E) ** exponent, mu_range)
      lam = mu * 2 nu' / (1 - 2 nu'),   nu' = min(nu, max_poisson_ratio)

  (lam/mu is the exact Lame ratio for nu'; nu is capped because lam -> inf as nu -> 0.5). The
  order of stiffnesses is preserved; absolute values are sim units, not Pa.
* `build_assets(spec, directory) -> ObjectAssets`: writes the render mesh (.obj + .mtl), the
  texture (.png) and for soft objects the tetra mesh (.vtk); returns them with the surface points
  used as ground truth (rigid: object-frame points; soft: tetra node indices).
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field

import numpy as np
import yaml

from visgrasp_sim import tetmesh, textures

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_CATALOGUE = os.path.join(PACKAGE_DIR, "config", "objects.yaml")
RIGID_MESH_STEP = 0.01  # [m] longest edge along the profile of a rigid object's mesh
SHAPES = {"rigid": ("bottle", "cylinder"), "soft": ("ellipsoid", "croissant", "tube")}


@dataclass
class Jitter:
    pose: float = 0.0
    size: float = 0.0
    friction: float = 0.0
    stiffness: float = 0.0

    def validate(self):
        """pose in [0, 1] (1 = +-2 cm, +-0.5 rad); size, friction, stiffness in [0, 0.9]."""
        for name in ("pose", "size", "friction", "stiffness"):
            value = getattr(self, name)
            limit = 1.0 if name == "pose" else 0.9
            if not (math.isfinite(value) and 0.0 <= value <= limit):
                raise ValueError(f"{name} jitter must be within [0, {limit}], got {value}")


@dataclass
class ObjectSpec:
    name: str
    kind: str  # rigid | soft
    shape: str
    params: dict
    mass: float
    friction: float
    texture: dict
    description: str = ""
    youngs_modulus: float = 0.0
    poisson_ratio: float = 0.3
    damage_squeeze: float = 0.0  # soft: squeeze that crushes it (fraction of rest); 0 = never
    scale: float = 1.0  # size jitter factor, already applied to params
    offset_xy: tuple = (0.0, 0.0)  # pose jitter on the table
    yaw: float = 0.0

    @property
    def soft(self) -> bool:
        return self.kind == "soft"

    def extents(self) -> np.ndarray:
        """Bounding box size (x, y, z) at rest, object frame."""
        p = self.params
        if self.shape in ("bottle", "cylinder"):
            return np.array([2 * p["radius"], 2 * p["radius"], p["height"]])
        if self.shape == "ellipsoid":
            return 2 * np.asarray(p["semi_axes"], float)
        if self.shape == "croissant":
            return np.array([p["length"], p["width"], p["height"]])
        return np.array([2 * p["outer_radius"], 2 * p["outer_radius"], p["height"]])

    @property
    def height(self) -> float:
        return float(self.extents()[2])


@dataclass
class ObjectAssets:
    visual_obj: str
    texture_png: str
    vtk: str = ""
    tet_mesh: tetmesh.TetMesh | None = None
    surface_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # rigid
    surface_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # soft
    # Drawing mesh: rigid, vertices in the body frame; soft, faces index the tetra mesh's nodes.
    mesh_vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    mesh_faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), int))


def neohookean_parameters(youngs_modulus: float, poisson_ratio: float, mapping: dict):
    if not (math.isfinite(youngs_modulus) and youngs_modulus > 0):
        raise ValueError(f"Young's modulus must be > 0, got {youngs_modulus}")
    if not (math.isfinite(poisson_ratio) and 0.0 <= poisson_ratio < 0.5):
        raise ValueError(f"Poisson ratio must be within [0, 0.5), got {poisson_ratio}")
    ratio = youngs_modulus / mapping["reference_youngs_modulus"]
    mu = mapping["reference_mu"] * ratio ** mapping["exponent"]
    low, high = mapping["mu_range"]
    mu = float(min(max(mu, low), high))
    nu = min(poisson_ratio, mapping["max_poisson_ratio"])
    lam = mu * 2 * nu / (1 - 2 * nu)
    return mu, lam, float(mapping["damping"])


class Catalogue:
    def __init__(self, data: dict):
        if not isinstance(data, dict) or not isinstance(data.get("objects"), dict):
            raise ValueError("catalogue yaml needs an 'objects' mapping")
        self.mapping = data.get("soft_material_mapping", {})
        self._specs = {}
        for name, entry in data["objects"].items():
            self._specs[name] = self._parse(name, entry)

    @staticmethod
    def _parse(name, entry) -> ObjectSpec:
        entry = dict(entry)
        kind, shape = entry.pop("kind", None), entry.pop("shape", None)
        if kind not in SHAPES or shape not in SHAPES[kind]:
            raise ValueError(f"object {name}: bad kind/shape {kind}/{shape}")
        spec = ObjectSpec(
            name=name,
            kind=kind,
            shape=shape,
            mass=float(entry.pop("mass")),
            friction=float(entry.pop("friction")),
            texture=entry.pop("texture", {}),
            description=entry.pop("description", name),
            youngs_modulus=float(entry.pop("youngs_modulus", 0.0)),
            poisson_ratio=float(entry.pop("poisson_ratio", 0.3)),
            damage_squeeze=float(entry.pop("damage_squeeze", 0.0)),
            params=entry,
        )
        if spec.mass <= 0 or spec.friction <= 0:
            raise ValueError(f"object {name}: mass and friction must be > 0")
        if spec.soft and spec.youngs_modulus <= 0:
            raise ValueError(f"object {name}: soft objects need youngs_modulus > 0")
        if not (math.isfinite(spec.damage_squeeze) and 0.0 <= spec.damage_squeeze < 1.0):
            raise ValueError(f"object {name}: damage_squeeze must be within [0, 1)")
        if shape in tetmesh.CELL_RATIOS and "cells" in spec.params:
            try:
                tetmesh.cell_counts(spec.params["cells"], shape)
            except ValueError as error:
                raise ValueError(f"object {name}: {error}") from None
        return spec

    @property
    def names(self):
        return list(self._specs)

    def get(self, name: str, seed: int = 0, jitter: Jitter | None = None) -> ObjectSpec:
        if name not in self._specs:
            raise KeyError(f"unknown object {name!r}; catalogue has {self.names}")
        jitter = jitter or Jitter()
        jitter.validate()
        spec = copy.deepcopy(self._specs[name])
        rng = np.random.default_rng(int(seed))
        draws = rng.uniform(-1.0, 1.0, 6)  # always drawn: same seed -> same stream
        spec.scale = 1.0 + jitter.size * draws[0]
        for key, value in spec.params.items():
            if key in ("radius", "height", "length", "width", "outer_radius", "inner_radius"):
                spec.params[key] = value * spec.scale
            elif key == "semi_axes":
                spec.params[key] = [v * spec.scale for v in value]
        spec.mass *= spec.scale**3
        spec.friction *= 1.0 + jitter.friction * draws[1]
        spec.youngs_modulus *= 1.0 + jitter.stiffness * draws[2]
        spec.offset_xy = (0.02 * jitter.pose * draws[3], 0.02 * jitter.pose * draws[4])
        spec.yaw = 0.5 * jitter.pose * draws[5]
        return spec

    def material(self, spec: ObjectSpec):
        return neohookean_parameters(spec.youngs_modulus, spec.poisson_ratio, self.mapping)


def load_catalogue(path: str | None = None) -> Catalogue:
    path = path or DEFAULT_CATALOGUE
    with open(path) as handle:
        return Catalogue(yaml.safe_load(handle))


# ------------------------------------------------------------------------------ assets
def _revolve(profile, segments=32):
    """Surface of revolution about z from a (radius, z) polyline; caps where radius is 0."""
    verts, faces = [], []
    rings = len(profile)
    for r, z in profile:
        for j in range(segments):
            a = 2 * np.pi * j / segments
            verts.append((r * np.cos(a), r * np.sin(a), z))
    for i in range(rings - 1):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            faces += [(a, b, d), (a, d, c)]
    verts = np.array(verts)
    faces = np.array(faces)
    # Drop degenerate triangles at the poles.
    keep = [len({tuple(np.round(verts[v], 9)) for v in f}) == 3 for f in faces]
    return verts, faces[np.array(keep)]


def _densify(profile, step):
    """The polyline with every segment split into pieces no longer than step. Short triangles
    keep TinyRenderer's bounding-box scan close to the pixels drawn (measured 1.3-1.6x cheaper
    for the bottle at 1 cm than with full-height side strips and a one-ring cap)."""
    out = [tuple(profile[0])]
    for (r0, z0), (r1, z1) in zip(profile[:-1], profile[1:], strict=False):
        pieces = max(1, int(math.ceil(math.hypot(r1 - r0, z1 - z0) / step)))
        out += [
            (r0 + (r1 - r0) * k / pieces, z0 + (z1 - z0) * k / pieces) for k in range(1, pieces + 1)
        ]
    return out


def _rigid_profile(spec: ObjectSpec):
    r, h = spec.params["radius"], spec.params["height"]
    z0 = -h / 2
    if spec.shape == "cylinder":
        return [(0, z0), (r, z0), (r, z0 + h), (0, z0 + h)]
    neck = 0.4 * r
    return [
        (0, z0),
        (r, z0),
        (r, z0 + h),
        (neck, z0 + h + 0.4 * r),
        (neck, z0 + h + 0.9 * r),
        (0, z0 + h + 0.9 * r),
    ]


def build_assets(spec: ObjectSpec, directory: str, gt_points: int = 24, seed: int = 0):
    os.makedirs(directory, exist_ok=True)
    stem = os.path.join(directory, spec.name)
    png = stem + ".png"
    textures.write_png(png, textures.make_texture(spec.texture, 128))
    obj = stem + ".obj"
    rng = np.random.default_rng(seed)
    if not spec.soft:
        verts, faces = _revolve(_densify(_rigid_profile(spec), RIGID_MESH_STEP))
        tetmesh.write_obj(verts, faces, obj, tile=0.06, texture=png)
        r, h = spec.params["radius"], spec.params["height"]
        # Ground-truth points on the side (upper 80%) and the top of the body.
        n_side = (gt_points * 3) // 4
        angle = rng.uniform(0, 2 * np.pi, n_side)
        z = rng.uniform(-0.3 * h, h / 2, n_side)
        side = np.column_stack([r * np.cos(angle), r * np.sin(angle), z])
        n_top = gt_points - n_side
        rad = (0.45 + 0.5 * np.sqrt(rng.uniform(0, 1, n_top))) * r
        ang = rng.uniform(0, 2 * np.pi, n_top)
        top = np.column_stack([rad * np.cos(ang), rad * np.sin(ang), np.full(n_top, h / 2)])
        return ObjectAssets(
            obj,
            png,
            surface_points=np.vstack([side, top]),
            mesh_vertices=verts,
            mesh_faces=faces,
        )
    p = spec.params
    if spec.shape == "ellipsoid":
        mesh = tetmesh.ellipsoid(p["semi_axes"], p.get("cells", 4))
    elif spec.shape == "croissant":
        mesh = tetmesh.croissant(
            p["length"], p["width"], p["height"], p.get("cells", 3), float(p.get("bend", 0.5))
        )
    else:
        mesh = tetmesh.tube(
            p["outer_radius"],
            p["inner_radius"],
            p["height"],
            int(p.get("n_theta", 12)),
            int(p.get("n_radial", 2)),
            int(p.get("n_z", 3)),
        )
    vtk = stem + ".vtk"
    tetmesh.write_vtk(mesh, vtk)
    faces = mesh.boundary_faces()
    used = np.unique(faces)
    remap = -np.ones(len(mesh.nodes), int)
    remap[used] = np.arange(len(used))
    tetmesh.write_obj(mesh.nodes[used], remap[faces], obj, tile=0.05, texture=png)
    nodes = farthest_point_sample(mesh.nodes, used, gt_points, rng)
    return ObjectAssets(obj, png, vtk=vtk, tet_mesh=mesh, surface_nodes=nodes, mesh_faces=faces)


def farthest_point_sample(points, candidates, count, rng):
    """`count` indices from candidates spread over the points (seeded start)."""
    candidates = np.asarray(candidates)
    count = min(count, len(candidates))
    chosen = [int(candidates[rng.integers(len(candidates))])]
    dist = np.linalg.norm(points[candidates] - points[chosen[0]], axis=1)
    while len(chosen) < count:
        nxt = int(candidates[int(np.argmax(dist))])
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(points[candidates] - points[nxt], axis=1))
    return np.array(chosen, int)
