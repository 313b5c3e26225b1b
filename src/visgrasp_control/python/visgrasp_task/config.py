"""Task parameters (read from config/task.yaml via the ROS parameter server or a plain dict)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from visgrasp_task.geometry import Pose


class ConfigError(ValueError):
    pass


@dataclass
class Speeds:
    approach: float = 0.10  # [m/s] free motion above the table
    descend: float = 0.04
    grasp_lift: float = 0.01  # the paper's slow upward motion while the law converges
    lift: float = 0.04
    transport: float = 0.08
    place: float = 0.03
    retreat: float = 0.06


@dataclass
class Timeouts:
    service: float = 5.0  # [s] for any service call / server wait
    stiffness: float = 30.0  # StiffNET may still be loading its encoder at the first goal
    gripper: float = 6.0  # one franka_gripper move (the real hand needs ~1 s per move)
    perception_start: float = 20.0
    locate: float = 3.0  # first tracked points above the pick pose (object centring)
    first_state: float = 3.0  # first controller state after tracking started
    state_stale: float = 1.0  # no controller state for this long -> failure
    tracks_lost: float = 0.5  # fewer than min_points valid (held: tracked) this long -> failure
    converge: float = 8.0  # extra time at the top of the slow lift before giving up
    settle: float = 3.0  # hand reaching the last waypoint
    homing: float = 30.0  # franka_gripper homing (gripper.home_before_first_goal)
    total: float = 180.0  # whole goal


@dataclass
class GripperLimits:
    open_width: float = 0.08
    open_speed: float = 0.1
    min_width: float = 0.0
    max_width: float = 0.08
    # Home the hand (franka_gripper homing: finds its stroke, needed after power-on or a finger
    # change) before the first goal this server runs, and again after a failed homing.
    home_before_first_goal: bool = False


@dataclass
class SlipDetection:
    drop: float = 0.12  # fall of the scaling factor below its converged value
    frames: int = 4  # consecutive frames beyond the drop
    # In the slow lift, s_f below 1 - drop with D above this x D_ref: the object stays behind.
    behind_d_ratio: float = 1.5
    # In the slow lift with the law at its squeeze floor, s_f below 1 - this: the object stays
    # behind (balls held but slid a few mm into the pads read 0.84-0.88 before they settled).
    behind_limited_drop: float = 0.18
    # Held object (law stopped): scaling per image axis, the least shrunk one counts; an axis
    # whose reference extent is below this share of the other's is left out.
    axis_min_share: float = 0.25
    # Held object: its points' centroid moved more than this x their RMS spread from where they
    # were when the law stopped (held objects here moved <= 0.33, sliding ones >= 0.8).
    max_shift: float = 0.5
    # Held object with fewer than min_points of the reference's points left: the shift alone is
    # judged on at least this many (a croissant sliding out carried 2 of its 4 points off the
    # image, and the goal ended tracks_lost instead of grasping again); 0 = off.
    shift_min_points: int = 2
    # Held object, all min_points tracked: its points' extent along one image axis changed by
    # more than this fraction (swing_ratio): it pivots about the pads; 0 = off.
    max_swing: float = 0.0


@dataclass
class CalibrationParams:
    store_path: str = "~/.ros/visgrasp/calibration.json"
    window: int = 15  # frames of D that must have settled
    max_relative_spread: float = 0.25
    max_d_min: float = 500.0  # larger stabilised D means unreliable tracking: refused
    timeout: float = 6.0  # [s] more ramp after the trial's lift, before giving up
    start_d_min: float = 0.5  # trial: the controller's D_min ramps from here ...
    d_min_rate: float = 1.5  # ... at this rate [1/s] (D_ref grows safety_factor times faster)
    ramp_period: float = 0.2  # [s] between D_min updates
    lift_sf_spread: float = 0.01  # s_f spread over the window while lifting = object follows
    min_lift: float = 0.005  # [m] of trial lift before the window counts (not min_converge_lift)


@dataclass
class BaselineParams:
    fixed_width: float = 0.045  # [m] fixed-width close baseline
    force: float = 20.0  # [N] force-threshold grasp baseline
    epsilon: float = 0.08  # [m] grasp epsilon (inner and outer): accept any contact width
    close_speed: float = 0.05  # [m/s]
    hold_time: float = 0.5  # [s] after closing, before lifting


@dataclass
class RegraspParams:
    attempts: int = 1  # grasps again after the object slipped in the lift (0: give up at once)
    d_min_factor: float = 1.5  # each new grasp with D_min (the law's reference) this much higher
    max_squeeze: float = 0.0  # controller max_squeeze for grasps after the first; 0 = unchanged
    # Deformable: grasps after the first close at most this fraction of the width the first one
    # held beyond it (the controller's w_min, set for them); 0 = no such floor.
    max_extra_squeeze: float = 0.0
    # Deformable: ... and hold at least this fraction tighter than it (the controller's
    # max_contact_width, set for them); 0 = no such cap. Below max_extra_squeeze.
    min_extra_squeeze: float = 0.0
    # Lost tracks in the grasp phase (dwell, slow lift) and, deformable mode, in the lift (and
    # lift_hold) count as a slip there: grasp again.
    after_tracks_lost: bool = True
    # Deformable: the slow lift reaching grasp_lift_max unconverged is a slip (grasp again)
    # while attempts remain; with the arm still there any s_f is steady, held or not.
    after_slow_lift_top: bool = True


@dataclass
class RecloseParams:
    """Deformable, width held after convergence: the slow lift drags a soft object's surface
    with the pads and D rises far above D_ref; the law reads that as over-squeeze and opens (up
    to its re-open cap). Before the fast lift the fingers go back to the narrowest width the
    slow lift measured, where the object already bore the squeeze."""

    d_ratio: float = 0.0  # D above this x D_ref at convergence; 0 = off
    min_gap: float = 0.001  # [m] only when held more than this wider than the narrowest width
    speed: float = 0.02  # [m/s] finger speed of the move


@dataclass
class Workspace:
    """Box (world frame) every grasp-point position must stay in: pick and place footprints and
    each hand target on the way (approach, descent, lift, transport, retreat)."""

    lower: list = field(default_factory=lambda: [0.25, -0.35, -0.02])  # [m] x, y, z
    upper: list = field(default_factory=lambda: [0.75, 0.35, 0.5])

    def outside(self, position) -> str:
        """'' when inside, else which coordinates are out, e.g. 'x 1.200 > 0.800'."""
        problems = []
        for axis, value, low, high in zip("xyz", position, self.lower, self.upper, strict=True):
            if value < low:
                problems.append(f"{axis} {value:.3f} < {low:.3f}")
            elif value > high:
                problems.append(f"{axis} {value:.3f} > {high:.3f}")
        return ", ".join(problems)


FRANKA_HAND_MAX_WIDTH = 0.08  # [m] the Franka Hand's stroke
FRANKA_HAND_MAX_FORCE = 140.0  # [N] its peak grasp force (70 N continuous)
GRASP_METHODS = ("visual", "fixed_width", "force")
CENTER_AXES = ("fingers", "both")


@dataclass
class TaskConfig:
    # Where objects are picked: the object's footprint on the table (world), z = table top.
    pick_pose: Pose = field(default_factory=lambda: Pose([0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]))
    # Default place target (object footprint on the table) when the goal gives none.
    place_pose: Pose = field(default_factory=lambda: Pose([0.5, 0.15, 0.0], [1.0, 0.0, 0.0, 0.0]))
    # Hand orientation for all motions (x, y, z, w); the hand's z axis points down by default.
    hand_orientation: list = field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    # When true, motions keep the hand orientation measured at the start of the goal instead.
    keep_start_orientation: bool = False
    # Grasp point (finger-pad centre) above the table, per object text, and the default.
    grasp_height: float = 0.04
    grasp_heights: dict = field(default_factory=dict)
    # panda_hand origin -> grasp point along the hand z axis; replaced by robot_description's
    # hand -> tcp_frame transform when that is available.
    tcp_offset: float = 0.105
    tcp_frame: str = "panda_grasptarget"
    approach_height: float = 0.10  # [m] above the pick / place pose
    # From the approach height the hand is moved over the object seen by the wrist camera: the
    # tracked points are triangulated from two views locate_baseline apart (along the fingers) and
    # the middle of their footprint is used. An object seen farther than max_center_offset from
    # pick_pose (along both axes, whatever center_axes) is refused.
    center_on_object: bool = False
    # fingers: moved only along the finger closing axis, where the located point is within
    # ~2 mm; both: also along the pads, where it lands 7-16 mm towards the wrist camera.
    center_axes: str = "fingers"
    # [m] the located point moved this far along the pads away from the wrist camera's side
    # before use (the camera sees mostly the object's near side), per object text, and the
    # default; 0 = as triangulated.
    locate_camera_side_bias: float = 0.0
    locate_camera_side_biases: dict = field(default_factory=dict)
    max_center_offset: float = 0.04  # [m]
    locate_baseline: float = 0.04  # [m] hand moved between the two views
    locate_min_parallax: float = 0.02  # [rad] rays meeting at less give no depth
    grasp_lift_max: float = 0.05  # longest slow lift while the law converges
    lift_height: float = 0.10  # above the pick pose after convergence
    # [s] arm still at the lift height, slip watched, before the transport: a slip seen there
    # is grasped again (regrasp) like one in the lift; 0 = off.
    lift_hold: float = 1.0
    place_clearance: float = 0.003  # release this much above the place pose
    retreat_height: float = 0.10
    rate_hz: float = 50.0  # equilibrium pose stream
    # [m/s^2] every motion starts and ends at rest (trapezoidal speed profile).
    acceleration: float = 0.25
    position_tolerance: float = 0.01
    # Deformable mode: the arm stays still while the law closes the fingers on the object (the
    # hand needs ~1 s per command), until the measured width has settled; then the slow lift.
    grasp_dwell_max: float = 6.0
    dwell_settle: float = 0.6  # [s] width steady this long
    dwell_width_tolerance: float = 0.0008  # [m]
    dwell_reference: float = 0.8  # the dwell ends once D >= this x D_ref
    # Rigid mode: once the controller reports gripper contact, the slow lift pauses until its
    # grasp goal succeeded, at most this long [s] (0 = off; in the sim, with the Franka timing,
    # the grasp succeeded 5.5 s after contact).
    rigid_contact_dwell: float = 0.0
    # CONVERGED only counts once the hand has risen this much in the grasp phase (held = s_f
    # steady while moving up).
    min_converge_lift: float = 0.005
    # Fingers closed to this width or less after the grasp: nothing between them.
    empty_grasp_width: float = 0.012
    min_points: int = 3
    converged_frames: int = 3
    default_d_min: float = 10.0
    prior_path: str = ""
    # Stop the law (hold the width) once converged, instead of letting it run during transport
    # (where a tracking glitch would move the fingers); slip is then watched on the points.
    hold_after_converged: bool = True
    # visual = the paper's law; fixed_width / force = the benchmark's baselines (no perception).
    grasp_method: str = "visual"
    baseline: BaselineParams = field(default_factory=BaselineParams)
    speeds: Speeds = field(default_factory=Speeds)
    timeouts: Timeouts = field(default_factory=Timeouts)
    gripper: GripperLimits = field(default_factory=GripperLimits)
    slip: SlipDetection = field(default_factory=SlipDetection)
    calibration: CalibrationParams = field(default_factory=CalibrationParams)
    workspace: Workspace = field(default_factory=Workspace)
    regrasp: RegraspParams = field(default_factory=RegraspParams)
    reclose: RecloseParams = field(default_factory=RecloseParams)

    def grasp_height_for(self, object_text: str) -> float:
        return float(self.grasp_heights.get(object_text, self.grasp_height))

    def camera_side_bias_for(self, object_text: str) -> float:
        return float(self.locate_camera_side_biases.get(object_text, self.locate_camera_side_bias))

    def validate(self) -> TaskConfig:
        for group in (self.speeds, self.timeouts):
            for item in fields(group):
                value = getattr(group, item.name)
                if not (math.isfinite(value) and value > 0):
                    raise ConfigError(f"{item.name} must be positive, got {value}")
        limits = self.gripper
        if not (0 <= limits.min_width < limits.max_width <= FRANKA_HAND_MAX_WIDTH):
            raise ConfigError(f"bad gripper width range [{limits.min_width}, {limits.max_width}]")
        if not (limits.min_width <= limits.open_width <= limits.max_width):
            raise ConfigError(f"open_width {limits.open_width} outside the gripper range")
        if not limits.open_speed > 0:
            raise ConfigError("open_speed must be positive")
        for name in (
            "approach_height",
            "grasp_lift_max",
            "lift_height",
            "retreat_height",
            "grasp_height",
            "tcp_offset",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 < value < 1.0):
                raise ConfigError(f"{name} must be in (0, 1) m, got {value}")
        for key, value in self.grasp_heights.items():
            if not (isinstance(value, (int, float)) and 0 < value < 1.0):
                raise ConfigError(f"grasp_heights.{key} must be in (0, 1) m, got {value}")
        try:
            self.hand_orientation = list(Pose([0, 0, 0], self.hand_orientation).orientation)
        except (TypeError, ValueError) as error:
            raise ConfigError(f"hand_orientation (x y z w): {error}") from error
        if self.lift_height < self.grasp_lift_max:
            raise ConfigError("lift_height must be at least grasp_lift_max")
        for name, value in (
            ("min_converge_lift", self.min_converge_lift),
            ("calibration.min_lift", self.calibration.min_lift),
        ):
            if not (math.isfinite(value) and 0 <= value < self.grasp_lift_max):
                raise ConfigError(f"{name} must be in [0, grasp_lift_max), got {value}")
        for name in ("max_center_offset", "locate_baseline"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 < value < 0.5):
                raise ConfigError(f"{name} must be in (0, 0.5) m, got {value}")
        biases = {"locate_camera_side_bias": self.locate_camera_side_bias}
        biases.update(
            (f"locate_camera_side_biases.{k}", v) for k, v in self.locate_camera_side_biases.items()
        )
        for name, bias in biases.items():
            if not (isinstance(bias, (int, float)) and 0 <= bias <= self.max_center_offset):
                raise ConfigError(f"{name} must be in [0, max_center_offset] m, got {bias}")
        if not (math.isfinite(self.locate_min_parallax) and 0 < self.locate_min_parallax < 1):
            raise ConfigError(
                f"locate_min_parallax must be in (0, 1) rad, got {self.locate_min_parallax}"
            )
        if not (math.isfinite(self.acceleration) and self.acceleration > 0):
            raise ConfigError(f"acceleration must be positive [m/s^2], got {self.acceleration}")
        if not (self.rate_hz > 0 and self.position_tolerance > 0):
            raise ConfigError("rate_hz and position_tolerance must be positive")
        if self.grasp_method not in GRASP_METHODS:
            raise ConfigError(f"grasp_method must be one of {GRASP_METHODS}")
        if self.center_axes not in CENTER_AXES:
            raise ConfigError(f"center_axes must be one of {CENTER_AXES}")
        base = self.baseline
        if not (limits.min_width <= base.fixed_width <= limits.max_width):
            raise ConfigError(f"baseline.fixed_width {base.fixed_width} outside the gripper range")
        if not (
            0 < base.force <= FRANKA_HAND_MAX_FORCE and base.epsilon >= 0 and base.close_speed > 0
        ):
            raise ConfigError(
                f"baseline force must be in (0, {FRANKA_HAND_MAX_FORCE:.0f}] N (the Franka Hand's "
                "peak), close_speed positive, epsilon >= 0"
            )
        if self.min_points < 3:
            raise ConfigError("min_points must be at least 3 (Procrustes needs 3 points)")
        if not (math.isfinite(self.lift_hold) and 0 <= self.lift_hold <= 10):
            raise ConfigError(f"lift_hold must be in [0, 10] s, got {self.lift_hold}")
        if not (math.isfinite(self.rigid_contact_dwell) and 0 <= self.rigid_contact_dwell <= 30):
            raise ConfigError(
                f"rigid_contact_dwell must be in [0, 30] s, got {self.rigid_contact_dwell}"
            )
        if not 0 < self.dwell_reference <= 1:
            raise ConfigError(f"dwell_reference must be in (0, 1], got {self.dwell_reference}")
        if self.converged_frames < 1 or self.slip.frames < 1:
            raise ConfigError("converged_frames and slip.frames must be at least 1")
        if not (0 < self.slip.drop < 1):
            raise ConfigError("slip.drop must be in (0, 1)")
        if not (math.isfinite(self.slip.behind_d_ratio) and self.slip.behind_d_ratio >= 1):
            raise ConfigError("slip.behind_d_ratio must be >= 1")
        if not (self.slip.drop <= self.slip.behind_limited_drop < 1):
            raise ConfigError(
                f"slip.behind_limited_drop must be in [slip.drop, 1), got "
                f"{self.slip.behind_limited_drop}"
            )
        reclose = self.reclose
        if not (math.isfinite(reclose.d_ratio) and (reclose.d_ratio == 0 or reclose.d_ratio >= 1)):
            raise ConfigError(f"reclose.d_ratio must be 0 (off) or >= 1, got {reclose.d_ratio}")
        if not (math.isfinite(reclose.min_gap) and 0 <= reclose.min_gap < 0.02):
            raise ConfigError(f"reclose.min_gap must be in [0, 0.02) m, got {reclose.min_gap}")
        if not (math.isfinite(reclose.speed) and 0 < reclose.speed <= 0.2):
            raise ConfigError(f"reclose.speed must be in (0, 0.2] m/s, got {reclose.speed}")
        if not (0 < self.slip.axis_min_share <= 1):
            raise ConfigError("slip.axis_min_share must be in (0, 1]")
        if not (math.isfinite(self.slip.max_shift) and self.slip.max_shift > 0):
            raise ConfigError("slip.max_shift must be > 0")
        if not (0 <= self.slip.max_swing < 1):
            raise ConfigError("slip.max_swing must be in [0, 1) (0 = off)")
        if self.slip.shift_min_points < 0:
            raise ConfigError("slip.shift_min_points must be >= 0 (0 = off)")
        if not (math.isfinite(self.default_d_min) and self.default_d_min > 0):
            raise ConfigError("default_d_min must be positive")
        box = self.workspace
        bounds = [*box.lower, *box.upper]
        if len(box.lower) != 3 or len(box.upper) != 3 or not all(math.isfinite(v) for v in bounds):
            raise ConfigError("workspace lower and upper must be three finite values each [m]")
        if not all(low < high for low, high in zip(box.lower, box.upper, strict=True)):
            raise ConfigError(f"workspace lower {box.lower} must be below upper {box.upper}")
        for name in ("pick_pose", "place_pose"):
            if problem := box.outside(getattr(self, name).position):
                raise ConfigError(f"{name} outside the workspace ({problem})")
        regrasp = self.regrasp
        if not 0 <= regrasp.attempts <= 5:
            raise ConfigError(f"regrasp.attempts must be in [0, 5], got {regrasp.attempts}")
        if not (math.isfinite(regrasp.d_min_factor) and 1.0 <= regrasp.d_min_factor <= 10.0):
            raise ConfigError(
                f"regrasp.d_min_factor must be in [1, 10], got {regrasp.d_min_factor}"
            )
        # The controller's dynamic_reconfigure range of max_squeeze.
        if not (math.isfinite(regrasp.max_squeeze) and 0.0 <= regrasp.max_squeeze <= 0.9):
            raise ConfigError(f"regrasp.max_squeeze must be in [0, 0.9], got {regrasp.max_squeeze}")
        extra = regrasp.max_extra_squeeze
        if not (math.isfinite(extra) and 0.0 <= extra <= 0.9):
            raise ConfigError(f"regrasp.max_extra_squeeze must be in [0, 0.9], got {extra}")
        tighter = regrasp.min_extra_squeeze
        if not (math.isfinite(tighter) and 0.0 <= tighter <= 0.9):
            raise ConfigError(f"regrasp.min_extra_squeeze must be in [0, 0.9], got {tighter}")
        if tighter > 0 and extra > 0 and tighter >= extra:
            raise ConfigError(
                f"regrasp.min_extra_squeeze ({tighter}) must be below max_extra_squeeze ({extra})"
            )
        cal = self.calibration
        if cal.window < 2 or not cal.max_relative_spread > 0:
            raise ConfigError("calibration window >= 2 and max_relative_spread > 0 required")
        ramp = (cal.start_d_min, cal.d_min_rate, cal.ramp_period, cal.lift_sf_spread)
        if not all(math.isfinite(v) and v > 0 for v in ramp):
            raise ConfigError(
                "calibration start_d_min, d_min_rate, ramp_period and lift_sf_spread must be > 0"
            )
        return self


def _apply(target, values: dict, prefix: str) -> None:
    known = {item.name: item for item in fields(target)}
    for key, value in values.items():
        if key not in known:
            raise ConfigError(f"unknown task parameter {prefix}{key}")
        current = getattr(target, key)
        if isinstance(current, dict):
            if not isinstance(value, dict):
                raise ConfigError(f"{prefix}{key} must be a map")
            setattr(target, key, {" ".join(str(k).lower().split()): v for k, v in value.items()})
        elif isinstance(current, list):
            try:
                setattr(target, key, [float(v) for v in value])
            except (TypeError, ValueError) as error:
                raise ConfigError(f"{prefix}{key} must be a list of numbers: {error}") from error
        elif isinstance(current, Pose):
            setattr(target, key, Pose.from_dict(value, current.orientation))
        elif hasattr(current, "__dataclass_fields__"):
            if not isinstance(value, dict):
                raise ConfigError(f"{prefix}{key} must be a map")
            _apply(current, value, f"{prefix}{key}.")
        elif isinstance(current, bool):
            if not isinstance(value, bool):
                raise ConfigError(f"{prefix}{key} must be true or false, got {value!r}")
            setattr(target, key, value)
        else:
            try:
                setattr(target, key, type(current)(value))
            except (TypeError, ValueError) as error:
                raise ConfigError(f"{prefix}{key}: {error}") from error


# Keys of the node's parameters (config/task.yaml) that only the ROS wrapper reads.
ROS_ONLY_KEYS = (
    "names",
    "world_frame",
    "hand_frame",
    "hand_pose_source",
    "action_name",
    "arm_ee_offset",
)


def config_from_node_params(params: dict) -> TaskConfig:
    """TaskConfig from the pick_and_place_server's parameters (config/task.yaml)."""
    return config_from_dict({k: v for k, v in params.items() if k not in ROS_ONLY_KEYS})


def config_from_dict(values: dict | None) -> TaskConfig:
    """TaskConfig from nested dicts (unknown keys are errors, missing keys keep defaults)."""
    config = TaskConfig()
    try:
        _apply(config, values or {}, "")
    except ValueError as error:
        raise ConfigError(str(error)) from error
    return config.validate()
