"""TaskInterfaces backed by ROS topics, services and actions (the only rospy code of the task)."""

from __future__ import annotations

import math
import threading

import actionlib
import dynamic_reconfigure.client
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, JointState
from std_srvs.srv import Trigger

from visgrasp_msgs.msg import (
    GraspAction,
    GraspEpsilon,
    GraspGoal,
    GraspState,
    HomingAction,
    HomingGoal,
    MoveAction,
    MoveGoal,
    PickAndPlaceFeedback,
    TrackedPoints,
)
from visgrasp_msgs.srv import EstimateStiffness, StartGrasp, StartTracking
from visgrasp_task.geometry import Pose, tcp_of_hand
from visgrasp_task.kinematics import KinematicsError, UrdfTree
from visgrasp_task.state_machine import GraspSnapshot, StiffnessEstimate, TrackedFrame


def pose_from_msg(msg) -> Pose:
    p, q = msg.position, msg.orientation
    return Pose([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])


def pose_to_msg(pose: Pose, msg) -> None:
    (msg.position.x, msg.position.y, msg.position.z) = (float(v) for v in pose.position)
    o = msg.orientation
    (o.x, o.y, o.z, o.w) = (float(v) for v in pose.orientation)


def transform_to_pose(transform) -> Pose:
    t, q = transform.translation, transform.rotation
    return Pose([t.x, t.y, t.z], [q.x, q.y, q.z, q.w])


def arm_ee_offset(value) -> float:
    """The arm_ee_offset parameter [m]: where along hand_frame's z the arm controller's
    end-effector frame lies (franka's Cartesian impedance controller moves O_T_EE, 0.1034 m
    past panda_hand with the Franka Hand's default end effector; the simulator takes the hand's
    own pose, 0)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RuntimeError(f"arm_ee_offset must be a number [m], got {value!r}")
    if not (math.isfinite(value) and 0.0 <= value < 0.3):
        raise RuntimeError(f"arm_ee_offset must be in [0, 0.3) m, got {value}")
    return float(value)


class RosTaskIO:
    """One instance per node; `server` is the actionlib SimpleActionServer of the goal."""

    def __init__(self, server, params: dict):
        self.server = server
        self.world_frame = params.get("world_frame", "world")
        self.hand_frame = params.get("hand_frame", "panda_hand")
        self.hand_pose_source = params.get("hand_pose_source", "tf")
        self.service_timeout = float(params.get("service_timeout", 5.0))
        self.stiffness_timeout = float(params.get("stiffness_timeout", 30.0))
        self.min_width = float(params.get("min_width", 0.0))
        self.max_width = float(params.get("max_width", 0.08))
        self.arm_ee_offset = arm_ee_offset(params.get("arm_ee_offset", 0.0))
        names = params.get("names", {})
        if not isinstance(names, dict):
            raise RuntimeError(f"names must be a map of topic and service names, got {names!r}")
        self._lock = threading.Lock()
        self._state: GraspSnapshot | None = None
        self._state_msg: GraspState | None = None
        self._seq = 0
        self._finger_width: float | None = None
        self._points: TrackedFrame | None = None
        self._points_seq = 0
        self._joint_positions: dict[str, float] = {}
        self._camera_matrix: np.ndarray | None = None
        self.pose_pub = rospy.Publisher(
            names.get("equilibrium_pose", "/equilibrium_pose"), PoseStamped, queue_size=1
        )
        rospy.Subscriber(
            names.get("grasp_state", "/grasp_controller/state"),
            GraspState,
            self._on_state,
            queue_size=5,
        )
        rospy.Subscriber(
            names.get("tracked_points", "/perception/tracked_points"),
            TrackedPoints,
            self._on_points,
            queue_size=5,
        )
        rospy.Subscriber(
            names.get("camera_info", "/camera/camera_info"),
            CameraInfo,
            self._on_camera_info,
            queue_size=1,
        )
        gripper_ns = names.get("gripper_ns", "/franka_gripper").rstrip("/")
        rospy.Subscriber(gripper_ns + "/joint_states", JointState, self._on_fingers, queue_size=5)
        self.move_client = actionlib.SimpleActionClient(gripper_ns + "/move", MoveAction)
        self.grasp_client = actionlib.SimpleActionClient(gripper_ns + "/grasp", GraspAction)
        self.homing_client = actionlib.SimpleActionClient(gripper_ns + "/homing", HomingAction)
        self.gripper_homed = False
        self.tf_buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.tree = None
        if self.hand_pose_source == "joint_states":
            try:
                self.tree = UrdfTree(rospy.get_param("robot_description", ""))
            except KinematicsError as error:
                raise RuntimeError(
                    f"hand_pose_source joint_states needs a URDF: {error}"
                ) from error
            rospy.Subscriber(
                names.get("joint_states", "/joint_states"),
                JointState,
                self._on_joints,
                queue_size=5,
            )
        self.services = {
            "perception_start": (names.get("perception_start", "/perception/start"), StartTracking),
            "perception_stop": (names.get("perception_stop", "/perception/stop"), Trigger),
            "controller_start": (
                names.get("controller_start", "/grasp_controller/start"),
                StartGrasp,
            ),
            "controller_stop": (names.get("controller_stop", "/grasp_controller/stop"), Trigger),
            "controller_reset": (names.get("controller_reset", "/grasp_controller/reset"), Trigger),
            "stiffness": (names.get("stiffness", "/stiffnet/estimate"), EstimateStiffness),
        }
        self.controller_name = names.get("controller", "/grasp_controller")
        self._reconfigure = None
        self._saved_params: dict[str, float] = {}  # values before controller_set_param

    # ----- subscriptions -----
    def _on_state(self, msg: GraspState) -> None:
        with self._lock:
            self._seq += 1
            self._state_msg = msg
            self._state = GraspSnapshot(
                seq=self._seq,
                received=rospy.get_time(),
                mode=msg.mode,
                phase=msg.phase,
                epoch=msg.epoch,
                valid_points=msg.valid_points,
                dissimilarity=msg.dissimilarity,
                reference_dissimilarity=msg.reference_dissimilarity,
                scaling_factor=msg.scaling_factor,
                commanded_width=msg.commanded_width,
                measured_width=msg.measured_width,
                status=msg.status,
                fault=msg.fault,
                squeeze_limited=msg.squeeze_limited,
                gripper_contact=msg.gripper_contact,
                gripper_grasped=msg.gripper_grasped,
            )

    def _on_points(self, msg: TrackedPoints) -> None:
        count = len(msg.points)
        pixels = np.array([[p.x, p.y] for p in msg.points], dtype=float).reshape(count, 2)
        visible = np.ones(count, dtype=bool)
        if len(msg.visible) == count:
            visible = np.array(msg.visible, dtype=bool)
        visible &= np.all(np.isfinite(pixels), axis=1)
        frame_id = msg.header.frame_id.lstrip("/")
        with self._lock:
            self._points_seq += 1
            self._points = TrackedFrame(self._points_seq, msg.epoch, pixels, visible, frame_id)

    def _on_camera_info(self, msg: CameraInfo) -> None:
        k = np.array(msg.K, dtype=float).reshape(3, 3) if len(msg.K) == 9 else None
        valid = k is not None and np.all(np.isfinite(k)) and k[0, 0] > 0 and k[1, 1] > 0
        with self._lock:
            self._camera_matrix = k if valid else None

    def camera_model(self, frame_id: str) -> tuple[np.ndarray, np.ndarray] | None:
        with self._lock:
            k = self._camera_matrix
        if k is None or not frame_id:
            return None
        camera = self._world_from(frame_id)
        return None if camera is None else (k, camera)

    def tracked_points(self) -> TrackedFrame | None:
        with self._lock:
            return self._points

    def _on_fingers(self, msg: JointState) -> None:
        if len(msg.position) >= 2 and all(math.isfinite(p) for p in msg.position[:2]):
            self._finger_width = float(msg.position[0] + msg.position[1])

    def _on_joints(self, msg: JointState) -> None:
        if len(msg.name) != len(msg.position):
            return
        with self._lock:
            for name, value in zip(msg.name, msg.position, strict=True):
                if math.isfinite(value):
                    self._joint_positions[name] = float(value)

    # ----- TaskInterfaces -----
    def now(self) -> float:
        return rospy.get_time()

    def sleep(self, seconds: float) -> None:
        rospy.sleep(seconds)

    def is_preempted(self) -> bool:
        return rospy.is_shutdown() or self.server.is_preempt_requested()

    def hand_pose(self) -> Pose | None:
        world_from_hand = self._world_from(self.hand_frame)
        return None if world_from_hand is None else Pose.from_matrix(world_from_hand)

    def _world_from(self, frame: str) -> np.ndarray | None:
        """Latest world <- frame transform (4x4) from the URDF and joint states, or tf."""
        if self.tree is not None:
            with self._lock:
                positions = dict(self._joint_positions)
            try:
                return self.tree.transform(self.world_frame, frame, positions)
            except (KinematicsError, ValueError):
                return None
        try:
            stamped = self.tf_buffer.lookup_transform(self.world_frame, frame, rospy.Time(0))
        except (
            tf2_ros.LookupException,
            tf2_ros.ConnectivityException,
            tf2_ros.ExtrapolationException,
        ):
            return None
        return transform_to_pose(stamped.transform).matrix()

    def command_pose(self, pose: Pose) -> None:
        """Sends the hand pose as the pose of the arm controller's end-effector frame."""
        msg = PoseStamped()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.world_frame
        if self.arm_ee_offset:
            pose = Pose(tcp_of_hand(pose, self.arm_ee_offset), pose.orientation)
        pose_to_msg(pose, msg.pose)
        self.pose_pub.publish(msg)

    def gripper_move(self, width: float, speed: float, timeout: float) -> tuple[bool, str]:
        if not (math.isfinite(width) and self.min_width <= width <= self.max_width):
            return False, f"refused width {width} outside [{self.min_width}, {self.max_width}]"
        if not (math.isfinite(speed) and speed > 0):
            return False, f"refused speed {speed}"
        return self._run_action(
            self.move_client, MoveGoal(width=width, speed=speed), timeout, f"move to {width:.3f} m"
        )

    def gripper_home(self, timeout: float) -> tuple[bool, str]:
        ok, error = self._run_action(self.homing_client, HomingGoal(), timeout, "homing")
        self.gripper_homed = ok
        return ok, error

    def gripper_grasp(self, width, epsilon, speed, force, timeout) -> tuple[bool, str]:
        values = (width, epsilon, speed, force)
        if not all(math.isfinite(v) for v in values) or not (
            self.min_width <= width <= self.max_width and epsilon >= 0 and speed > 0 and force > 0
        ):
            return False, f"refused grasp {values}"
        goal = GraspGoal(
            width=width,
            epsilon=GraspEpsilon(inner=epsilon, outer=epsilon),
            speed=speed,
            force=force,
        )
        return self._run_action(self.grasp_client, goal, timeout, f"grasp with {force:.0f} N")

    def _run_action(self, client, goal, timeout: float, what: str) -> tuple[bool, str]:
        if not client.wait_for_server(rospy.Duration(self.service_timeout)):
            return False, f"gripper action server not available for {what}"
        client.send_goal(goal)
        if not client.wait_for_result(rospy.Duration(timeout)):
            client.cancel_goal()
            return False, f"{what} timed out after {timeout:.1f} s"
        result = client.get_result()
        if result is None:
            return False, f"{what} returned no result (state {client.get_state()})"
        return bool(result.success), result.error

    def gripper_width(self) -> float | None:
        return self._finger_width

    def _call(self, key: str, *args, timeout: float | None = None):
        name, kind = self.services[key]
        try:
            rospy.wait_for_service(name, timeout or self.service_timeout)
            return rospy.ServiceProxy(name, kind)(*args), ""
        except rospy.ROSException as error:
            return None, f"{name} not available: {error}"
        except rospy.ServiceException as error:
            return None, f"{name} failed: {error}"

    def perception_start(self, prompt: str, timeout: float) -> tuple[bool, str, int]:
        response, error = self._call("perception_start", prompt, timeout=timeout)
        if response is None:
            return False, error, 0
        return bool(response.success), response.message, int(response.epoch)

    def perception_stop(self) -> tuple[bool, str]:
        return self._trigger("perception_stop")

    def controller_start(self, mode, object_text, d_min, initial_width) -> tuple[bool, str]:
        response, error = self._call("controller_start", mode, object_text, d_min, initial_width)
        if response is None:
            return False, error
        return bool(response.success), response.message

    def controller_stop(self) -> tuple[bool, str]:
        return self._trigger("controller_stop")

    def controller_reset(self) -> tuple[bool, str]:
        return self._trigger("controller_reset")

    def _reconfigure_client(self):
        if self._reconfigure is None:
            self._reconfigure = dynamic_reconfigure.client.Client(
                self.controller_name, timeout=self.service_timeout
            )
        return self._reconfigure

    def controller_set_param(self, name: str, value: float | None) -> tuple[bool, str]:
        # Through the controller's dynamic_reconfigure server, which applies it mid-grasp.
        try:
            client = self._reconfigure_client()
            if value is None:
                if name not in self._saved_params:
                    return True, "nothing to restore"
                applied = self._apply(client, name, self._saved_params[name])
                if applied is None:
                    del self._saved_params[name]  # kept for a retry until the restore went through
                return applied is None, applied or ""
            if name not in self._saved_params:
                configuration = client.get_configuration(self.service_timeout)
                self._saved_params[name] = float(configuration[name])
            applied = self._apply(client, name, float(value))
            return applied is None, applied or ""
        except (
            rospy.ROSException,
            rospy.ServiceException,
            dynamic_reconfigure.DynamicReconfigureParameterException,
            KeyError,
            TypeError,
        ) as error:
            rospy.logwarn("task: %s dynamic_reconfigure %s: %s", self.controller_name, name, error)
            return False, f"{self.controller_name} dynamic_reconfigure {name}: {error}"

    def _apply(self, client, name: str, value: float) -> str | None:
        # The server clamps a value outside the .cfg range and answers what it applied.
        applied = float(client.update_configuration({name: value})[name])
        if math.isclose(applied, value, rel_tol=1e-9, abs_tol=1e-12):
            return None
        message = f"{self.controller_name} applied {name} {applied:g}, not {value:g}"
        rospy.logwarn("task: %s", message)
        return message

    def controller_get_param(self, name: str) -> float | None:
        if name in self._saved_params:
            return self._saved_params[name]  # the configured value, before this task's set
        try:
            configuration = self._reconfigure_client().get_configuration(self.service_timeout)
            return float(configuration[name])
        except (rospy.ROSException, rospy.ServiceException, KeyError, TypeError) as error:
            rospy.logwarn("task: %s dynamic_reconfigure %s: %s", self.controller_name, name, error)
            return None

    def _trigger(self, key: str) -> tuple[bool, str]:
        response, error = self._call(key)
        if response is None:
            rospy.logwarn("task: %s", error)
            return False, error
        return bool(response.success), response.message

    def grasp_state(self) -> GraspSnapshot | None:
        with self._lock:
            return self._state

    def estimate_stiffness(self, text: str) -> StiffnessEstimate:
        response, error = self._call("stiffness", text, timeout=self.stiffness_timeout)
        if response is None:
            return StiffnessEstimate(False, error)
        return StiffnessEstimate(
            bool(response.success),
            response.message,
            float(response.youngs_modulus_gpa),
            response.mode,
        )

    def feedback(self, phase: str, state: GraspSnapshot | None) -> None:
        rospy.loginfo("pick_and_place: phase %s", phase)
        feedback = PickAndPlaceFeedback(phase=phase)
        with self._lock:
            if self._state_msg is not None:
                feedback.grasp_state = self._state_msg
        if self.server.is_active():
            self.server.publish_feedback(feedback)

    # ----- goal frames -----
    def to_world(self, stamped: PoseStamped) -> Pose:
        pose = pose_from_msg(stamped.pose)
        frame = stamped.header.frame_id.lstrip("/")
        if frame in ("", self.world_frame):
            return pose
        transform = self.tf_buffer.lookup_transform(
            self.world_frame, frame, rospy.Time(0), rospy.Duration(self.service_timeout)
        )
        world_from_frame = transform_to_pose(transform.transform).matrix()
        return Pose.from_matrix(world_from_frame @ pose.matrix())


def finite_pose(stamped: PoseStamped) -> bool:
    p, q = stamped.pose.position, stamped.pose.orientation
    values = np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w])
    return bool(np.all(np.isfinite(values)))
