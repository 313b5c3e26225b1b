"""Headless Bullet world: Franka arm + Hand, wrist camera, table and one catalogue object.

ROS-free; everything runs on the world's own sim clock (`World.time`, seconds), so a run is
deterministic for a seed. Typical use::

    from visgrasp_sim.world import World
    world = World()                                   # config/sim.yaml + camera.yaml + objects.yaml
    world.reset("mozzarella", seed=3, jitter=Jitter(pose=0.5))   # hand open around the object
    world.set_gripper_width(0.045, speed=0.05)        # finger spring setpoint (no action logic)
    world.step_for(1.0)                                # physics steps of physics dt
    pos, quat = world.hand_pose()
    world.set_hand_target(pos + [0, 0, 0.1], quat)    # equilibrium pose of panda_hand in world
    world.step_for(1.5)
    frame = world.render()                             # Frame: rgb, mask (255 = object), depth
    gt = world.ground_truth(frame)                     # GroundTruth: pose, lifted, points, ...

API summary
-----------
World(sim_config=None, camera_config=None, catalogue=None, assets_dir=None)
    Configs are dicts (missing keys from the package yaml files) or yaml paths.
reset(object_name, seed=0, jitter=None, hand_position=None, timing_model=None, initial_width=None)
    Rebuild the scene (deformable world for soft objects), place the object (with jitter), put
    the open hand around it at its grasp height (plus object.start_hand_offset) and let it
    settle. Returns the ObjectSpec used. World.grasp_height(spec) gives the finger-pad height.
step(n=1) / step_for(seconds)
    Advance physics; arm follows the filtered equilibrium pose through IK + joint motors; each
    finger is a spring-damper toward its setpoint; the gripper action logic advances.
set_hand_target(position, quat_xyzw) / hand_pose() / hand_target()
    The target is clipped to robot.workspace (and fingertips above the table); target_clipped
    tells whether the last one was.
set_gripper_width(width, speed) / gripper_width()
    Direct finger command (a franka-style move without the action timing), width in [0, 0.08].
gripper : visgrasp_sim.gripper.GripperServer on the Bullet fingers (submit/cancel goals);
    pop_gripper_events() returns its events since the last call.
render(segmentation=True) -> Frame(rgb (H, W, 3) uint8, mask (H, W) uint8, depth (H, W) m, stamp)
camera : groundtruth.PinholeCamera;  camera_pose() -> 4x4 world_from_optical
ground_truth(frame=None) -> GroundTruth (object pose, height above table, lifted, compression,
    slip, in_contact, points_world (N, 3), points_cam (N, 3), pixels (N, 2), visible (N,),
    peak_squeeze (while both fingers press its sides) and damaged: the squeeze window's upper
    edge, see objects.yaml damage_squeeze)
profile_timings(stem) -> context manager: Bullet's profile timings of the steps inside are
    written to stem_<k>.json (Chrome trace events; what bench_soft counts solver iterations in)
object_surface() -> (vertices (N, 3) world, triangles (M, 3)): the object's mesh as it is now
    (a soft body's deformed tetra-mesh boundary), for drawing
joint_state() -> (names, positions, velocities) for the 7 arm + 2 finger joints
link_transforms() -> [(parent, child, position, quat_xyzw)] for tf (world ... camera_optical_frame)
robot_description() -> URDF text (same robot as simulated, camera links included)
close()
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np
import pybullet
import pybullet_data
import yaml
from pybullet_utils import bullet_client

from visgrasp_sim import catalogue as cat
from visgrasp_sim import gripper as gl
from visgrasp_sim import tetmesh, textures
from visgrasp_sim.backdrop import TableBackdrop
from visgrasp_sim.fileio import atomic_write
from visgrasp_sim.groundtruth import (
    PinholeCamera,
    matrix_to_quat,
    pose_matrix,
    quat_to_matrix,
    to_frame,
)
from visgrasp_sim.layers import KeptLayer, composite, window_around

CONFIG_DIR = os.path.join(cat.PACKAGE_DIR, "config")
ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
HAND_DOWN = (1.0, 0.0, 0.0, 0.0)  # panda_hand z down, fingers along world y
FINGER_TIP_OFFSET = 0.105  # panda_hand origin -> point between the finger pads [m]
# The hand's collision mesh ends 3.5 cm above the pad centre: an object taller than the grasp
# height + this touches the palm (a bottle pressed there tilted and lost its tracked points).
PALM_ABOVE_PADS = 0.035  # [m]
PALM_CLEARANCE = 0.005  # [m] gap World.grasp_height leaves between the object top and the palm
PADS_BELOW_TOP = 0.01  # [m] the pad centre at least this far below the object's top
PAD_HALF_WIDTH = 0.01  # [m] half the width of a Franka Hand finger pad
OBJECT_RGBA = (1.0, 1.0, 1.0, 1.0)  # the object's colour (its texture shows unchanged)


def load_yaml_config(value, default_name):
    """dict | path | None -> dict merged over the package's config/<default_name>."""
    with open(os.path.join(CONFIG_DIR, default_name)) as handle:
        base = yaml.safe_load(handle)
    if value is None:
        return base
    if isinstance(value, str):
        with open(value) as handle:
            value = yaml.safe_load(handle) or {}
    return _merge(base, value)


def _merge(base, override):
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


@dataclass
class Frame:
    rgb: np.ndarray
    mask: np.ndarray
    depth: np.ndarray
    stamp: float


@dataclass
class GroundTruth:
    stamp: float
    name: str
    position: np.ndarray
    orientation: np.ndarray  # quat xyzw
    height_above_table: float
    lifted: bool
    compression: float
    slip: float
    in_contact: bool
    points_world: np.ndarray
    points_cam: np.ndarray
    pixels: np.ndarray
    visible: np.ndarray
    peak_squeeze: float = 0.0  # largest squeeze since reset (fraction of the rest extent)
    damaged: bool = False  # peak_squeeze reached the object's damage_squeeze


class BulletFingers(gl.FingerBackend):
    """Two prismatic finger joints, each a spring-damper (torque mode) toward a moving setpoint."""

    def __init__(self, client, robot, joints, cfg, max_width=0.08, object_deformable=False):
        self._p, self._robot, self._joints = client, robot, joints
        self.object_deformable = bool(object_deformable)
        self.k = float(cfg["stiffness"])
        self.d = float(cfg["damping"])
        self.max_force = float(cfg["max_force"])
        self.grasp_k = float(cfg["grasp_stiffness"])
        self.max_width = max_width
        self.mode = "move"
        self.force_limit = self.max_force
        width = self.width()
        self.setpoint = self.target = width
        self.speed = 0.1
        self._last_forces = np.zeros(2)
        for joint in joints:
            self._p.setJointMotorControl2(robot, joint, pybullet.VELOCITY_CONTROL, force=0.0)

    def finger_positions(self):
        states = self._p.getJointStates(self._robot, self._joints)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def width(self) -> float:
        return float(np.sum(self.finger_positions()[0]))

    def command_move(self, width, speed):
        self.mode, self.force_limit = "move", self.max_force
        self.setpoint = min(max(self.width(), 0.0), self.max_width)
        self.target, self.speed = float(width), float(speed)

    def command_grasp(self, width, speed, force):
        self.mode, self.force_limit = "grasp", max(float(force) / 2.0, 0.0)
        self.setpoint = min(max(self.width(), 0.0), self.max_width)
        self.target, self.speed = 0.0, float(speed)

    def command_hold(self):
        self.command_move(self.width(), 0.1)
        self.setpoint = self.target

    def setpoint_reached(self) -> bool:
        return abs(self.setpoint - self.target) < 1e-9

    def setpoint_lag(self) -> float:
        return abs(self.width() - self.setpoint)

    def blocked_by_deformable(self) -> bool:
        # Only the hand's fingers and the object collide between the pads: in a soft-object
        # scene whatever holds them short of the setpoint is the soft body.
        return self.object_deformable

    def force_saturated(self) -> bool:
        return self.mode == "grasp" and bool(
            np.all(np.abs(self._last_forces) >= self.force_limit * 0.999)
        )

    def apply(self, dt):
        """Advance the setpoint and command the finger forces for the next physics step."""
        step = self.speed * dt
        self.setpoint += max(-step, min(step, self.target - self.setpoint))
        q, qd = self.finger_positions()
        k = self.grasp_k if self.mode == "grasp" else self.k
        forces = k * (self.setpoint / 2.0 - q) - self.d * qd
        forces = np.clip(forces, -self.force_limit, self.force_limit)
        self._last_forces = forces
        self._p.setJointMotorControlArray(
            self._robot, self._joints, pybullet.TORQUE_CONTROL, forces=forces.tolist()
        )


class World:
    def __init__(self, sim_config=None, camera_config=None, catalogue=None, assets_dir=None):
        self.config = load_yaml_config(sim_config, "sim.yaml")
        self.camera_config = load_yaml_config(camera_config, "camera.yaml")
        cam = self.camera_config
        self.camera = PinholeCamera(
            int(cam["width"]),
            int(cam["height"]),
            float(cam["fov_y_deg"]),
            float(cam["near"]),
            float(cam["far"]),
        )
        render = self.config.get("render", {})
        self._layered = render.get("layered", True)
        if not isinstance(self._layered, bool):
            raise ValueError(f"render.layered must be true or false, got {self._layered!r}")
        rotation = float(render.get("rotation_tolerance", 1e-3))
        self._robot_layer = KeptLayer(
            {"fingers": float(render.get("finger_tolerance", 2e-5)), "rotation": rotation}
        )
        self._object_layer = KeptLayer(
            {"points": float(render.get("object_tolerance", 2e-5)), "rotation": rotation}
        )
        self.render_counts = {"layered": 0, "single": 0}  # frames by how render() drew them
        self.catalogue = catalogue if catalogue is not None else cat.load_catalogue()
        self._own_assets = assets_dir is None
        self.assets_dir = assets_dir or tempfile.mkdtemp(prefix="visgrasp_sim_")
        os.makedirs(self.assets_dir, exist_ok=True)
        self._p = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        self._urdf_path = self._write_robot_urdf()
        self.spec = None
        self.time = 0.0
        self.robot = None
        self._resets = 0
        self._asset_dir = None
        self._backdrop = None  # ray-cast table (config table.draw), built at the first reset

    # ----------------------------------------------------------------------------- scene
    def reset(
        self,
        object_name,
        seed=0,
        jitter=None,
        hand_position=None,
        timing_model=None,
        initial_width=None,
    ):
        spec = fit_between_fingers(self.catalogue.get(object_name, seed, jitter))
        cfg, phys = self.config, self.config["physics"]
        if initial_width is None:
            initial_width = float(cfg["fingers"]["initial_width"])
        if not (math.isfinite(initial_width) and 0.0 <= initial_width <= 0.08):
            raise ValueError(f"initial_width must be within [0, 0.08], got {initial_width}")
        if hand_position is not None and not np.all(np.isfinite(hand_position)):
            raise ValueError("hand_position must be finite")
        # A fresh physics server per scene: resetSimulation leaves soft-body state behind that
        # made each later soft scene slower (measured +20-50% per reset).
        self._p.disconnect()
        self._p = p = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        p.resetSimulation(pybullet.RESET_USE_DEFORMABLE_WORLD if spec.soft else 0)
        self.dt = float(phys["soft_timestep"] if spec.soft else phys["rigid_timestep"])
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=int(phys["solver_iterations"]),
            deterministicOverlappingPairs=1,
        )
        p.setGravity(0, 0, float(phys["gravity"]))
        self.spec = spec
        self._build_table()
        self._build_robot()
        table_top = self.table_top
        xy = np.array(cfg["object"]["position"], float) + np.array(spec.offset_xy)
        center = np.array([xy[0], xy[1], table_top + spec.height / 2 + 0.002])
        orient = pybullet.getQuaternionFromEuler([0, 0, spec.yaw])
        # A fresh folder per reset: Bullet may cache meshes and textures by file name.
        self._resets += 1
        asset_dir = os.path.join(self.assets_dir, f"{spec.name}_{seed}_{self._resets}")
        self.assets = cat.build_assets(spec, asset_dir, int(cfg["object"]["gt_points"]), seed)
        self._spawn_object(spec, center, orient)
        if self._asset_dir and self._asset_dir != asset_dir:
            shutil.rmtree(self._asset_dir, ignore_errors=True)
        self._asset_dir = asset_dir
        self._rest_quat = np.asarray(orient, float)
        self._rest_nodes = self._all_nodes() if spec.soft else None
        grasp_height = self.grasp_height(spec)
        if hand_position is None:
            above = float(cfg["object"].get("start_hand_offset", 0.0))
            hand_position = [
                center[0],
                center[1],
                table_top + grasp_height + FINGER_TIP_OFFSET + above,
            ]
        self._set_arm_pose(np.asarray(hand_position, float), HAND_DOWN)
        gcfg = dict(cfg["gripper"])
        if timing_model is not None:
            gcfg["timing_model"] = timing_model
        self.fingers = BulletFingers(
            p, self.robot, self._finger_idx, cfg["fingers"], object_deformable=spec.soft
        )
        self._set_finger_width(initial_width)
        self.gripper = gl.GripperServer(
            gl.GripperConfig(
                timing_model=gcfg["timing_model"],
                command_latency=float(gcfg["command_latency"]),
                state_rate=float(gcfg["state_rate"]),
                stall_timeout=float(gcfg["stall_timeout"]),
                min_grasp_force=float(gcfg["min_grasp_force"]),
                move_tolerance=float(gcfg["move_tolerance"]),
            ),
            self.fingers,
        )
        self._gripper_events = []
        self._contact_ref = None
        self._slip = 0.0
        self._rest_extent = None
        self._last_contact_check = -math.inf
        self.step_for(float(cfg["object"].get("settle_time", 0.25)))
        self._rest_nodes = self._all_nodes() if spec.soft else self._object_points_world()
        self._rest_extent = self._extent_between_pads(self._rest_nodes)
        self._peak_squeeze = 0.0
        self._rest_quat = np.asarray(orient, float)
        return spec

    @staticmethod
    def grasp_height(spec):
        """Height of the finger-pad centre above the table for this object: its middle, or as
        low as the palm clears its top by PALM_CLEARANCE, and PADS_BELOW_TOP below the top."""
        h = spec.height
        lowest = h - PALM_ABOVE_PADS + PALM_CLEARANCE
        return max(0.012, min(max(h / 2.0, lowest), h - PADS_BELOW_TOP))

    def _build_table(self):
        p, t = self._p, self.config["table"]
        half = [float(v) for v in t["half_extents"]]
        center = [float(v) for v in t["center"]]
        col = p.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        # Visual: only the top face (a box costs TinyRenderer ~3 full-screen triangle pairs).
        png = os.path.join(self.assets_dir, "table.png")
        quad = os.path.join(self.assets_dir, "table_top.obj")
        draw = t.get("draw", "raycast")
        if draw not in ("raycast", "bullet"):
            raise ValueError(f"table.draw must be raycast or bullet, got {draw!r}")
        tile = 2 * max(half[0], half[1])
        texture = None
        if not os.path.exists(quad):
            texture = textures.make_texture(t["texture"], 256)
            textures.write_png(png, texture)
            hx, hy, hz = half
            corners = np.array([[-hx, -hy, hz], [hx, -hy, hz], [hx, hy, hz], [-hx, hy, hz]])
            tetmesh.write_obj(corners, np.array([[0, 1, 2], [0, 2, 3]]), quad, tile=tile)
        vis = p.createVisualShape(pybullet.GEOM_MESH, fileName=quad, rgbaColor=[1, 1, 1, 1])
        self.table = p.createMultiBody(0, col, vis, center)
        p.changeVisualShape(self.table, -1, textureUniqueId=p.loadTexture(png))
        p.changeDynamics(self.table, -1, lateralFriction=0.6)
        self.table_top = center[2] + half[2]
        if draw == "bullet":
            self._backdrop = None
            return
        if self._backdrop is None:
            backdrop = TableBackdrop(
                textures.make_texture(t["texture"], 256) if texture is None else texture,
                center[:2],
                half[:2],
                self.table_top,
                tile,
                self.camera,
            )
            self._calibrate_backdrop(backdrop, center)
            self._backdrop = backdrop  # only once calibrated
        p.changeVisualShape(self.table, -1, rgbaColor=[1, 1, 1, 0])  # TinyRenderer skips it

    def _calibrate_backdrop(self, backdrop, center):
        """TinyRenderer's lighting gain for the ray-cast table, from one frame of the table alone
        seen from 25 cm above its centre (the scene holds only the table at this point)."""
        world_from_optical = np.eye(4)
        world_from_optical[:3, :3] = np.diag([1.0, -1.0, -1.0])  # optical z straight down
        world_from_optical[:3, 3] = [center[0], center[1], self.table_top + 0.25]
        rgb, _, seg = self._tiny_render(world_from_optical, segmentation=True)
        backdrop.fit_gain(rgb, seg == self.table, world_from_optical)

    def _build_robot(self):
        p, r = self._p, self.config["robot"]
        self.robot = p.loadURDF(
            self._urdf_path,
            [float(v) for v in r["base_position"]],
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
        self._joint_idx, self._link_idx, self._parent = {}, {}, {}
        for j in range(p.getNumJoints(self.robot)):
            info = p.getJointInfo(self.robot, j)
            self._joint_idx[info[1].decode()] = j
            self._link_idx[info[12].decode()] = j
            self._parent[info[12].decode()] = info[16]
        self._arm_idx = [self._joint_idx[n] for n in ARM_JOINTS]
        self._finger_idx = [self._joint_idx[n] for n in FINGER_JOINTS]
        self._hand_idx = self._link_idx[r["hand_link"]]
        self._camera_idx = self._link_idx[self.camera_config["frame_id"]]
        info = [p.getJointInfo(self.robot, j) for j in self._arm_idx]
        self._lower = [i[8] for i in info]
        self._upper = [i[9] for i in info]
        self._home = [float(v) for v in r["home_joints"]]
        if len(self._home) != len(ARM_JOINTS):
            raise ValueError(f"robot.home_joints needs {len(ARM_JOINTS)} values")
        # Only the hand and fingers collide (cheaper, and the arm never brushes the table) and
        # are drawn: pybullet draws a link without a visual by its collision mesh, and TinyRenderer
        # skips a fully transparent one (the wrist camera never sees the arm).
        hand_links = {self._hand_idx, *self._finger_idx}
        for link in range(-1, p.getNumJoints(self.robot)):
            if link not in hand_links:
                p.setCollisionFilterGroupMask(self.robot, link, 0, 0)
                p.changeVisualShape(self.robot, link, rgbaColor=[0.0, 0.0, 0.0, 0.0])
        self._robot_layer.clear()
        self._object_layer.clear()
        self._robot_colours = [
            (shape[1], shape[7])
            for shape in p.getVisualShapeData(self.robot)
            if shape[1] in hand_links
        ]
        for link in self._finger_idx:
            p.changeDynamics(
                self.robot, link, lateralFriction=float(self.config["fingers"]["friction"])
            )
        g = float(self.config["physics"]["gravity"])
        self._gravity_links = []
        if r.get("gravity_compensation", True):
            for link in range(p.getNumJoints(self.robot)):
                mass = p.getDynamicsInfo(self.robot, link)[0]
                if mass > 0:
                    self._gravity_links.append((link, [0.0, 0.0, -mass * g]))

    def _spawn_object(self, spec, center, orient):
        p, a = self._p, self.assets
        if spec.soft:
            mu, lam, damping = self.catalogue.material(spec)
            self.object = p.loadSoftBody(
                a.visual_obj,
                simFileName=a.vtk,
                basePosition=center.tolist(),
                baseOrientation=orient,
                mass=spec.mass,
                useNeoHookean=1,
                NeoHookeanMu=mu,
                NeoHookeanLambda=lam,
                NeoHookeanDamping=damping,
                collisionMargin=0.001,
                frictionCoeff=spec.friction,
                useSelfCollision=0,
                useFaceContact=1,
            )
            if self.object < 0:
                raise RuntimeError(f"Bullet could not load soft body {a.vtk}")
        else:
            r, h = spec.params["radius"], spec.params["height"]
            col = p.createCollisionShape(pybullet.GEOM_CYLINDER, radius=r, height=h)
            vis = p.createVisualShape(pybullet.GEOM_MESH, fileName=a.visual_obj)
            self.object = p.createMultiBody(spec.mass, col, vis, center.tolist(), orient)
            p.changeDynamics(
                self.object,
                -1,
                lateralFriction=spec.friction,
                spinningFriction=0.001,
                rollingFriction=0.0001,
            )
        p.changeVisualShape(
            self.object, -1, textureUniqueId=p.loadTexture(a.texture_png), rgbaColor=OBJECT_RGBA
        )
        self._object_colours = [(-1, OBJECT_RGBA)]

    def _write_robot_urdf(self):
        src = os.path.join(pybullet_data.getDataPath(), self.config["robot"]["urdf"])
        if not os.path.isabs(self.config["robot"]["urdf"]) and not os.path.exists(src):
            raise FileNotFoundError(src)
        src = self.config["robot"]["urdf"] if os.path.isabs(self.config["robot"]["urdf"]) else src
        with open(src) as handle:
            text = handle.read()
        mesh_dir = os.path.join(os.path.dirname(src), "meshes") + "/"
        text = text.replace("package://meshes/", mesh_dir)
        text = text.replace('filename="meshes/', f'filename="{mesh_dir}')
        cam = self.camera_config
        pos = np.array(cam["position"], float)
        look = np.array(cam["look_at"], float) - pos
        if np.linalg.norm(look) < 1e-6:
            raise ValueError("camera look_at must differ from its position")
        z = look / np.linalg.norm(look)
        # Image right = -hand y (fingers left and right in the image), image down = z x right.
        x = -(np.array([0.0, 1.0, 0.0]) - z[1] * z)
        if np.linalg.norm(x) < 1e-6:
            raise ValueError("camera must not look along the finger axis")
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        rot = np.column_stack([x, y, z])  # hand_from_optical
        # camera_link: REP 103 body frame (x forward = optical z, y left = -x, z up = -y).
        link_rot = rot @ np.array([[0, -1, 0], [0, 0, -1], [1, 0, 0]])
        rpy_link = _matrix_to_rpy(link_rot)
        rpy_opt = _matrix_to_rpy(link_rot.T @ rot)
        inertial = (
            '<inertial><mass value="0.001"/>'
            '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>'
        )
        extra = (
            f'  <link name="{cam["link_frame_id"]}">{inertial}</link>\n'
            f'  <joint name="camera_joint" type="fixed"><parent link="panda_hand"/>'
            f'<child link="{cam["link_frame_id"]}"/>'
            f'<origin xyz="{pos[0]} {pos[1]} {pos[2]}" rpy="{rpy_link[0]} {rpy_link[1]} '
            f'{rpy_link[2]}"/></joint>\n'
            f'  <link name="{cam["frame_id"]}">{inertial}</link>\n'
            f'  <joint name="camera_optical_joint" type="fixed"><parent link="'
            f'{cam["link_frame_id"]}"/><child link="{cam["frame_id"]}"/>'
            f'<origin xyz="0 0 0" rpy="{rpy_opt[0]} {rpy_opt[1]} {rpy_opt[2]}"/></joint>\n'
        )
        text = text.replace("</robot>", extra + "</robot>")
        self._urdf_text = text
        path = os.path.join(self.assets_dir, "panda_visgrasp.urdf")
        atomic_write(path, _render_cheap_urdf(text))
        return path

    def robot_description(self) -> str:
        """URDF text with file:// mesh URIs (for rviz / KDL)."""
        mesh_dir = (
            os.path.join(
                os.path.dirname(
                    os.path.join(pybullet_data.getDataPath(), self.config["robot"]["urdf"])
                ),
                "meshes",
            )
            + "/"
        )
        return self._urdf_text.replace(f'filename="{mesh_dir}', f'filename="file://{mesh_dir}')

    # ----------------------------------------------------------------------------- arm
    def _ik(self, position, quat, iterations=None):
        """Joint positions for a panda_hand pose, seeded with the current joint state."""
        iterations = int(iterations or self.config["robot"]["ik_iterations"])
        sol = self._p.calculateInverseKinematics(
            self.robot,
            self._hand_idx,
            list(position),
            list(quat),
            maxNumIterations=iterations,
            residualThreshold=1e-7,
        )
        return np.clip(np.array(sol[:7]), self._lower, self._upper)

    def _set_arm_pose(self, position, quat):
        p = self._p
        for j, q in zip(self._arm_idx, self._home, strict=False):
            p.resetJointState(self.robot, j, q)
        for _ in range(20):
            q = self._ik(position, quat, 200)
            for j, v in zip(self._arm_idx, q, strict=False):
                p.resetJointState(self.robot, j, float(v))
        self._target_pos = np.array(position, float)
        self._target_quat = np.array(quat, float)
        self.target_clipped = False
        self._filtered_pos = self._target_pos.copy()
        self._filtered_quat = self._target_quat.copy()
        self._arm_q = np.array([p.getJointState(self.robot, j)[0] for j in self._arm_idx])
        self._command_arm(self._arm_q)

    def _command_arm(self, q):
        r = self.config["robot"]
        n = len(self._arm_idx)
        self._p.setJointMotorControlArray(
            self.robot,
            self._arm_idx,
            pybullet.POSITION_CONTROL,
            targetPositions=list(q),
            forces=[float(r["joint_force"])] * n,
            positionGains=[float(r["position_gain"])] * n,
        )

    def set_hand_target(self, position, quat=HAND_DOWN):
        """Equilibrium pose of panda_hand in world (like the Cartesian impedance controller)."""
        position = np.asarray(position, float).reshape(3)
        quat = np.asarray(quat, float).reshape(4)
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(quat))):
            raise ValueError("hand target must be finite")
        norm = np.linalg.norm(quat)
        if norm < 1e-6:
            raise ValueError("hand target quaternion has zero norm")
        low, high = (np.asarray(v, float) for v in self.config["robot"]["workspace"])
        low = low.copy()
        low[2] = max(low[2], self.table_top + 0.11)  # fingertips stay above the table
        clipped = np.clip(position, low, high)
        self.target_clipped = bool(np.any(clipped != position))
        self._target_pos, self._target_quat = clipped, quat / norm

    def hand_target(self):
        return self._target_pos.copy(), self._target_quat.copy()

    def hand_pose(self):
        state = self._p.getLinkState(self.robot, self._hand_idx, computeForwardKinematics=True)
        return np.array(state[4]), np.array(state[5])

    def _update_arm(self, dt):
        r = self.config["robot"]
        alpha = min(1.0, dt / max(float(r["filter_time_constant"]), 1e-6))
        delta = alpha * (self._target_pos - self._filtered_pos)
        max_step = float(r["max_linear_speed"]) * dt
        norm = np.linalg.norm(delta)
        if norm > max_step:
            delta *= max_step / norm
        self._filtered_pos = self._filtered_pos + delta
        q0, q1 = self._filtered_quat, self._target_quat
        if np.dot(q0, q1) < 0:
            q1 = -q1
        angle = 2 * math.acos(min(1.0, abs(float(np.dot(q0, q1)))))
        frac = alpha
        if angle * alpha > float(r["max_angular_speed"]) * dt:
            frac = float(r["max_angular_speed"]) * dt / angle
        q = q0 + frac * (q1 - q0)
        self._filtered_quat = q / np.linalg.norm(q)
        self._arm_q = self._ik(self._filtered_pos, self._filtered_quat)
        self._command_arm(self._arm_q)

    # ----------------------------------------------------------------------------- gripper
    def _set_finger_width(self, width):
        for j in self._finger_idx:
            self._p.resetJointState(self.robot, j, width / 2.0)
        self.fingers.command_move(width, 0.1)

    def set_gripper_width(self, width, speed=0.1):
        """Finger setpoint without the action logic; width clipped to [0, max]; NaN rejected."""
        width, speed = float(width), float(speed)
        if not (math.isfinite(width) and math.isfinite(speed) and speed > 0):
            raise ValueError(f"bad gripper command width={width} speed={speed}")
        self.fingers.command_move(min(max(width, 0.0), self.fingers.max_width), speed)

    def gripper_width(self) -> float:
        return self.fingers.width()

    def pop_gripper_events(self):
        events, self._gripper_events = self._gripper_events, []
        return events

    # ----------------------------------------------------------------------------- stepping
    def step(self, n=1):
        for _ in range(int(n)):
            self._update_arm(self.dt)
            self.fingers.apply(self.dt)
            self._compensate_gravity()
            self._p.stepSimulation()
            self.time += self.dt
            self._gripper_events += self.gripper.update(self.time)
        if self.time - self._last_contact_check >= 0.01 - 1e-9:  # 100 Hz is enough for slip
            self._last_contact_check = self.time
            self._track_contact()

    def _compensate_gravity(self):
        """Cancel gravity on the robot's links, as the Franka controller does. Left in, the arm
        sags a little every step before its motors restore it, and the contact solve drags a
        pinched soft body along with the sag: it crept ~2 mm/s out of the fingers."""
        if not self._gravity_links:
            return
        states = self._p.getLinkStates(self.robot, [link for link, _ in self._gravity_links])
        for (link, force), state in zip(self._gravity_links, states, strict=True):
            self._p.applyExternalForce(
                self.robot, link, force, state[0], flags=pybullet.WORLD_FRAME
            )

    def step_for(self, seconds):
        self.step(max(0, int(round(seconds / self.dt))))

    @contextlib.contextmanager
    def profile_timings(self, stem: str):
        """Bullet's own profile timings (its BT_PROFILE scopes) of the steps inside, written by
        Bullet to stem_<k>.json (k counts the server's logging sessions)."""
        log = self._p.startStateLogging(pybullet.STATE_LOGGING_PROFILE_TIMINGS, stem)
        try:
            yield
        finally:
            self._p.stopStateLogging(log)

    # ----------------------------------------------------------------------------- camera
    def camera_pose(self) -> np.ndarray:
        """world_from_optical (4x4) of the wrist camera."""
        state = self._p.getLinkState(self.robot, self._camera_idx, computeForwardKinematics=True)
        return pose_matrix(state[4], state[5])

    def _tiny_render(self, world_from_optical, segmentation, window=None):
        """TinyRenderer frame of the image or of its pixel window (u0, v0, w, h): rgb (h, w, 3)
        uint8, depth buffer (h, w), segmentation or None."""
        cam = self.camera
        _, _, width, height = window or (0, 0, cam.width, cam.height)
        _, _, rgba, zbuf, seg = self._p.getCameraImage(
            width,
            height,
            viewMatrix=cam.view_matrix(world_from_optical),
            projectionMatrix=cam.projection_matrix(window),
            renderer=pybullet.ER_TINY_RENDERER,
            shadow=0,
            flags=0 if segmentation else pybullet.ER_NO_SEGMENTATION_MASK,
        )
        shape = (height, width)
        rgb = np.ascontiguousarray(np.asarray(rgba, np.uint8).reshape(shape + (4,))[..., :3])
        zbuf = np.asarray(zbuf, float).reshape(shape)
        return rgb, zbuf, np.asarray(seg).reshape(shape) if segmentation else None

    def _show(self, body, colours, visible):
        # Per link: every visual shape of the link (one each here) takes the colour.
        for link, rgba in colours:
            self._p.changeVisualShape(
                body, link, rgbaColor=[*rgba[:3], rgba[3] if visible else 0.0]
            )

    def _robot_state(self, world_from_optical):
        fingers, _ = self.fingers.finger_positions()
        return {"fingers": fingers, "rotation": world_from_optical[:3, :3]}

    def _object_state(self, world_from_optical):
        vertices, _ = self.object_surface()
        points = to_frame(vertices, world_from_optical)
        return {"points": points, "rotation": world_from_optical[:3, :3]}

    def _draw_alone(self, world_from_optical, hide, window=None):
        """TinyRenderer (rgb, z-buffer) with the bodies in hide [(body, colours)] hidden."""
        try:
            for body, colours in hide:
                self._show(body, colours, False)
            rgb, zbuf, _ = self._tiny_render(world_from_optical, False, window)
        finally:
            for body, colours in hide:
                self._show(body, colours, True)
        return rgb, zbuf

    def _render_layers(self, world_from_optical, mask):
        """Frame (rgb, z-buffer) composed from the robot and object layers, drawing only what
        changed; None when both move (one TinyRenderer pass is cheaper then)."""
        robot, obj = self._robot_layer, self._object_layer
        robot_state = self._robot_state(world_from_optical)
        object_state = self._object_state(world_from_optical)
        object_kept = obj.current(object_state)
        if not robot.current(robot_state):
            if not (robot.settled(robot_state) or object_kept):
                return None
            hide = [(self.object, self._object_colours)]
            robot.store(robot_state, self._draw_alone(world_from_optical, hide))
        rgb, zbuf = (a.copy() for a in robot.drawing)
        if not object_kept:
            cam = self.camera
            points = object_state["points"]
            pixels, _ = cam.project(points)
            window = window_around(pixels, points[:, 2] > cam.near, cam.width, cam.height)
            layer = None
            if window is not None:
                hide = [(self.robot, self._robot_colours)]
                layer = self._draw_alone(world_from_optical, hide, window)
            obj.store(object_state, (window, layer))
        window, layer = obj.drawing
        if window is not None:
            won = composite(rgb, zbuf, layer[0], layer[1], window)
            if mask is not None:
                u0, v0, w, h = window
                mask[v0 : v0 + h, u0 : u0 + w][won] = 255
        return rgb, zbuf

    def render(self, segmentation=True) -> Frame:
        cam = self.camera
        world_from_optical = self.camera_pose()
        mask = np.zeros((cam.height, cam.width), np.uint8)
        layered = None
        if self._backdrop is not None and self._layered:
            layered = self._render_layers(world_from_optical, mask if segmentation else None)
        self.render_counts["layered" if layered is not None else "single"] += 1
        if layered is not None:
            rgb, zbuf = layered
        else:
            rgb, zbuf, seg = self._tiny_render(world_from_optical, segmentation)
            if segmentation:
                mask[(seg & ((1 << 24) - 1)) == self.object] = 255
        depth = cam.depth_from_buffer(zbuf)
        if self._backdrop is not None:
            self._backdrop.fill(rgb, depth, zbuf, world_from_optical)
        return Frame(rgb, mask, depth, self.time)

    # ----------------------------------------------------------------------------- ground truth
    def _object_points_world(self):
        if self.spec.soft:
            _, nodes = self._p.getMeshData(
                self.object, -1, flags=pybullet.MESH_DATA_SIMULATION_MESH
            )
            return np.asarray(nodes, float)[self.assets.surface_nodes]
        pos, quat = self._p.getBasePositionAndOrientation(self.object)
        return self.assets.surface_points @ quat_to_matrix(quat).T + np.asarray(pos)

    def object_surface(self):
        """(vertices (N, 3) in world, triangles (M, 3) indices) of the object as it is now."""
        faces = self.assets.mesh_faces
        if self.spec.soft:
            return self._all_nodes(), faces
        pos, quat = self._p.getBasePositionAndOrientation(self.object)
        return self.assets.mesh_vertices @ quat_to_matrix(quat).T + np.asarray(pos), faces

    def _all_nodes(self):
        _, nodes = self._p.getMeshData(self.object, -1, flags=pybullet.MESH_DATA_SIMULATION_MESH)
        return np.asarray(nodes, float)

    def object_pose(self):
        if self.spec.soft:
            # Centroid, and the rotation that best maps the settled rest shape onto the nodes.
            nodes = self._all_nodes()
            rest = self._rest_nodes - self._rest_nodes.mean(axis=0)
            u, _, vt = np.linalg.svd((nodes - nodes.mean(axis=0)).T @ rest)
            fix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
            rotation = u @ fix @ vt @ quat_to_matrix(self._rest_quat)
            return nodes.mean(axis=0), matrix_to_quat(rotation)
        pos, quat = self._p.getBasePositionAndOrientation(self.object)
        return np.asarray(pos), np.asarray(quat)

    def finger_axis(self):
        _, quat = self.hand_pose()
        return quat_to_matrix(quat)[:, 1]

    def _pad_band(self, points, half_height=0.015):
        """Points between the finger pads: at their height and within their width (all points
        if none are). Without the width limit, the parts of an elongated object beside the pads
        counted in its extent across the fingers."""
        pos, quat = self.hand_pose()
        axes = quat_to_matrix(quat)
        rel = points - pos
        height = rel @ axes[:, 2] - FINGER_TIP_OFFSET
        lateral = rel @ axes[:, 0]
        band = points[(np.abs(height) < half_height) & (np.abs(lateral) < PAD_HALF_WIDTH)]
        return band if len(band) >= 2 else points

    @staticmethod
    def _extent_along(points, axis):
        proj = points @ axis
        return float(proj.max() - proj.min())

    def _finger_contacts(self):
        return [self._p.getContactPoints(self.robot, self.object, i) for i in self._finger_idx]

    @staticmethod
    def _fingers_touch(contacts):
        return all(len(points) > 0 for points in contacts)

    def _fingers_press_sides(self, contacts):
        """Both fingers push the object more along the closing axis than along the hand's
        vertical (contact normals weighted by their forces): squeezed between the pads, not
        pressed from above (descending pads resting on an object that fell read a squeeze by
        their gap)."""
        _, quat = self.hand_pose()
        axes = quat_to_matrix(quat)
        for points in contacts:
            force = np.zeros(3)
            for point in points:
                force += point[9] * np.asarray(point[7], float)  # normal force x normal on object
            if not abs(force @ axes[:, 1]) > abs(force @ axes[:, 2]):
                return False
        return True

    def _extent_between_pads(self, points):
        return self._extent_along(self._pad_band(points), self.finger_axis())

    def _squeeze(self, extent):
        """1 - extent / rest extent across the fingers; pads that sank into the mesh (finger gap
        below the extent) count by the gap."""
        return 1.0 - min(extent, self.gripper_width()) / max(self._rest_extent, 1e-9)

    def _track_contact(self):
        contacts = self._finger_contacts()
        if not self._fingers_touch(contacts):
            self._contact_ref = None
            return
        if self.spec.soft and self._rest_extent is not None and self._fingers_press_sides(contacts):
            extent = self._extent_between_pads(self._all_nodes())
            self._peak_squeeze = max(self._peak_squeeze, self._squeeze(extent))
        hand = pose_matrix(*self.hand_pose())
        pos, _ = self.object_pose()
        rel = np.linalg.inv(hand) @ np.append(pos, 1.0)
        if self._contact_ref is None:
            self._contact_ref = rel[:3]
        self._slip = float(np.linalg.norm(rel[:3] - self._contact_ref))

    def ground_truth(self, frame: Frame | None = None) -> GroundTruth:
        pos, quat = self.object_pose()
        if self.spec.soft:
            nodes = self._all_nodes()
            lowest = float(nodes[:, 2].min())
            extent = self._extent_between_pads(nodes)
            compression = extent / max(self._rest_extent, 1e-9)
        else:
            aabb_min, _ = self._p.getAABB(self.object)
            lowest = float(aabb_min[2])
            compression = 1.0
        height = lowest - self.table_top
        points = self._object_points_world()
        points_cam = to_frame(points, self.camera_pose())
        pixels, inside = self.camera.project(points_cam)
        visible = inside.copy()
        if frame is not None:
            cols = np.clip(np.round(pixels[:, 0]).astype(int), 0, self.camera.width - 1)
            rows = np.clip(np.round(pixels[:, 1]).astype(int), 0, self.camera.height - 1)
            # Visible: the rendered surface at the pixel is the object, at the point's depth.
            seen = frame.depth[rows, cols]
            visible &= (np.abs(points_cam[:, 2] - seen) < 0.006) & (frame.mask[rows, cols] > 0)
        contacts = self._finger_contacts()
        in_contact = self._fingers_touch(contacts)
        if self.spec.soft and in_contact and self._fingers_press_sides(contacts):
            self._peak_squeeze = max(self._peak_squeeze, self._squeeze(extent))
        limit = self.spec.damage_squeeze
        return GroundTruth(
            stamp=self.time,
            name=self.spec.name,
            position=pos,
            orientation=quat,
            height_above_table=height,
            lifted=bool(height > float(self.config["object"]["lift_threshold"])),
            compression=float(compression),
            slip=self._slip,
            in_contact=in_contact,
            points_world=points,
            points_cam=points_cam,
            pixels=pixels,
            visible=visible,
            peak_squeeze=self._peak_squeeze,
            damaged=bool(limit > 0.0 and self._peak_squeeze >= limit),
        )

    # ----------------------------------------------------------------------------- robot state
    def joint_state(self):
        idx = self._arm_idx + self._finger_idx
        states = self._p.getJointStates(self.robot, idx)
        return (list(ARM_JOINTS + FINGER_JOINTS), [s[0] for s in states], [s[1] for s in states])

    def link_transforms(self):
        """(parent, child, position, quat_xyzw) of every link relative to its parent link."""
        p = self._p
        base_pos, base_quat = p.getBasePositionAndOrientation(self.robot)
        out = [("world", "panda_link0", np.array(base_pos), np.array(base_quat))]
        world_from = {"panda_link0": pose_matrix(base_pos, base_quat)}
        names = {v: k for k, v in self._link_idx.items()}
        for link in range(p.getNumJoints(self.robot)):
            state = p.getLinkState(self.robot, link, computeForwardKinematics=True)
            world_from[names[link]] = pose_matrix(state[4], state[5])
        for link in range(p.getNumJoints(self.robot)):
            child = names[link]
            parent = (
                names.get(self._parent[child], "panda_link0")
                if self._parent[child] >= 0
                else "panda_link0"
            )
            rel = np.linalg.inv(world_from[parent]) @ world_from[child]
            out.append((parent, child, rel[:3, 3], matrix_to_quat(rel[:3, :3])))
        return out

    def close(self):
        try:
            self._p.disconnect()
        except pybullet.error:
            pass
        if self._own_assets:
            shutil.rmtree(self.assets_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


MAX_OBJECT_WIDTH = 0.074  # across the finger axis, so the open hand (0.08) fits around it


def width_across_fingers(spec, yaw=None):
    """Bounding width of the object along world y (the finger axis at reset) for a yaw."""
    yaw = spec.yaw if yaw is None else yaw
    ex, ey, _ = spec.extents()
    return abs(ex * math.sin(yaw)) + abs(ey * math.cos(yaw))


def fit_between_fingers(spec):
    """Shrink the yaw jitter of elongated objects until they fit the open hand; reject objects
    that are too wide at any yaw (e.g. after a large size jitter)."""
    if width_across_fingers(spec, 0.0) > MAX_OBJECT_WIDTH:
        raise ValueError(
            f"{spec.name} is {width_across_fingers(spec, 0.0):.3f} m wide: more than the "
            f"{MAX_OBJECT_WIDTH} m that fits the open hand (reduce size jitter)"
        )
    while width_across_fingers(spec) > MAX_OBJECT_WIDTH:
        spec.yaw *= 0.8
    return spec


def _matrix_to_rpy(m):
    m = np.asarray(m, float)
    pitch = math.asin(max(-1.0, min(1.0, -m[2, 0])))
    if abs(m[2, 0]) < 0.999999:
        roll = math.atan2(m[2, 1], m[2, 2])
        yaw = math.atan2(m[1, 0], m[0, 0])
    else:
        roll = 0.0
        yaw = math.atan2(-m[0, 1], m[1, 1])
    return roll, pitch, yaw


def _render_cheap_urdf(text):
    """The wrist camera only sees the hand: drop the arm's visuals (~100k triangles) and draw
    hand and fingers with their simplified collision meshes (TinyRenderer cost is per triangle)."""
    root = ElementTree.fromstring(text)
    for link in root.findall("link"):
        name = link.get("name", "")
        for visual in link.findall("visual"):
            if name in ("panda_hand", "panda_leftfinger", "panda_rightfinger"):
                for mesh in visual.iter("mesh"):
                    mesh.set("filename", mesh.get("filename").replace("/visual/", "/collision/"))
            else:
                link.remove(visual)
    return ElementTree.tostring(root, encoding="unicode")
