"""ROS side of sim_node: topics, tf, services and the sim-time main loop around a World."""

import math
import queue
import threading
import time

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Point, PoseStamped, TransformStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import ColorRGBA, Header
from std_srvs.srv import SetBool, SetBoolResponse
from visualization_msgs.msg import Marker

from visgrasp_msgs.msg import SimObjectState, TrackedPoints
from visgrasp_msgs.srv import ResetSim, ResetSimResponse, StepSim, StepSimResponse
from visgrasp_sim.catalogue import Jitter
from visgrasp_sim.pacing import FrameGate
from visgrasp_sim.ros.gripper_actions import GripperActionInterface

MAX_STEP_REQUEST = 100000


def stamp_of(seconds):
    return rospy.Time.from_sec(max(0.0, seconds))


class SimInterface:
    def __init__(self, world):
        self.world = world
        cfg = world.config
        self.node_cfg = cfg["node"]
        self.frame = self.node_cfg["world_frame"]
        self.requests = queue.Queue()
        self.paused = bool(self.node_cfg["start_paused"])
        self.epoch = 0
        self.pending_steps = 0
        self.current_object = str(self.node_cfg["object"])
        self._pose_lock = threading.Lock()
        self._latest_pose = None
        self.frame_gate = None
        self._ack_sub = None
        if self.node_cfg["frame_ack_topic"]:
            self.frame_gate = FrameGate(self.node_cfg["frame_ack_timeout"])

    # ------------------------------------------------------------------------------ setup
    def start(self):
        cfg = self.node_cfg
        try:
            self.world.reset(self.current_object, int(cfg["seed"]))
        except (KeyError, ValueError, TypeError, RuntimeError) as exc:
            rospy.logfatal("sim_node: cannot reset to %r: %s", self.current_object, exc)
            raise SystemExit(2) from exc
        rospy.set_param("robot_description", self.world.robot_description())
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.image_pub = rospy.Publisher(cfg["image_topic"], Image, queue_size=2)
        self.info_pub = rospy.Publisher(cfg["camera_info_topic"], CameraInfo, queue_size=2)
        self.mask_pub = rospy.Publisher(cfg["gt_mask_topic"], Image, queue_size=2)
        self.points_pub = rospy.Publisher(cfg["gt_points_topic"], TrackedPoints, queue_size=2)
        self.state_pub = rospy.Publisher(cfg["object_state_topic"], SimObjectState, queue_size=5)
        self.joint_pub = rospy.Publisher("/joint_states", JointState, queue_size=10)
        self.marker_pub = rospy.Publisher(cfg["object_marker_topic"], Marker, queue_size=2)
        self.tf = tf2_ros.TransformBroadcaster()
        self.gripper = GripperActionInterface(self.world.gripper, ns="/franka_gripper")
        rospy.Subscriber(cfg["equilibrium_pose_topic"], PoseStamped, self._on_pose, queue_size=1)
        if self.frame_gate is not None:
            self._ack_sub = rospy.Subscriber(
                cfg["frame_ack_topic"], Header, self._on_frame_done, queue_size=10
            )
        rospy.Service("/sim/reset", ResetSim, self._on_reset)
        rospy.Service("/sim/pause", SetBool, self._on_pause)
        rospy.Service("/sim/step", StepSim, self._on_step)
        self._next_camera = self.world.time
        self._next_joints = self.world.time
        self._next_marker = self.world.time
        self._last_clock = -1.0
        rospy.loginfo(
            "sim_node: %s, %s gripper timing, camera %dx%d @ %.0f Hz",
            self.current_object,
            self.world.gripper.config.timing_model,
            self.world.camera.width,
            self.world.camera.height,
            float(self.world.camera_config["rate"]),
        )

    # ------------------------------------------------------------------------------ callbacks
    def _on_pose(self, msg):
        with self._pose_lock:
            self._latest_pose = msg  # latest wins

    def _on_frame_done(self, msg):
        self.frame_gate.done(msg.stamp.to_sec())

    def _call(self, kind, payload, timeout=120.0):
        reply = queue.Queue(maxsize=1)
        self.requests.put((kind, payload, reply))
        try:
            return reply.get(timeout=timeout)
        except queue.Empty:
            return None

    def _on_reset(self, req):
        out = self._call("reset", req)
        if out is None:
            return ResetSimResponse(False, "reset timed out")
        return ResetSimResponse(*out)

    def _on_pause(self, req):
        out = self._call("pause", bool(req.data), 10.0)
        return SetBoolResponse(out is not None, "paused" if req.data else "running")

    def _on_step(self, req):
        out = self._call("step", int(req.steps), 600.0)
        if out is None:
            return StepSimResponse(False, "step timed out", self.world.time)
        return StepSimResponse(*out)

    # ------------------------------------------------------------------------------ requests
    def _handle_requests(self):
        with self._pose_lock:
            pose, self._latest_pose = self._latest_pose, None
        if pose is not None:
            self._apply_pose(pose)
        while True:
            try:
                kind, payload, reply = self.requests.get_nowait()
            except queue.Empty:
                return
            if kind == "reset":
                reply.put(self._reset(payload))
            elif kind == "pause":
                self.paused = payload
                reply.put(True)
            elif kind == "step":
                if not self.paused:
                    reply.put((False, "simulator is running; pause it first", self.world.time))
                elif not 0 < payload <= MAX_STEP_REQUEST:
                    reply.put(
                        (False, f"steps must be within [1, {MAX_STEP_REQUEST}]", self.world.time)
                    )
                else:
                    for _ in range(payload):
                        self._tick(1)
                    reply.put((True, f"stepped {payload}", self.world.time))

    def _apply_pose(self, msg):
        frame = msg.header.frame_id.lstrip("/")
        if frame not in ("", self.frame, "panda_link0"):
            rospy.logwarn_throttle(
                5.0, "sim_node: equilibrium pose in frame %r ignored (use %r)", frame, self.frame
            )
            return
        p, o = msg.pose.position, msg.pose.orientation
        try:
            self.world.set_hand_target([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])
        except ValueError as exc:
            rospy.logwarn_throttle(5.0, "sim_node: equilibrium pose rejected: %s", exc)

    def _reset(self, req):
        name = req.object_name or self.current_object
        try:
            jitter = Jitter(
                req.pose_jitter, req.size_jitter, req.friction_jitter, req.stiffness_jitter
            )
            jitter.validate()
            self.world.catalogue.get(name, req.seed, jitter)
        except (KeyError, ValueError) as exc:
            return False, str(exc)
        self.gripper.abort_all("simulator reset")
        self.world.reset(name, int(req.seed), jitter)
        self.gripper.server = self.world.gripper
        self.current_object = name
        self.epoch += 1
        self._next_camera = self.world.time
        return True, f"reset to {name} (seed {req.seed})"

    # ------------------------------------------------------------------------------ loop
    def spin(self):
        rtf = float(self.node_cfg["real_time_factor"])
        wall0, sim0 = time.monotonic(), self.world.time
        while not rospy.is_shutdown():
            self._handle_requests()
            if self.paused:
                self._publish_clock(force=True)
                time.sleep(0.01)
                wall0, sim0 = time.monotonic(), self.world.time
                continue
            self._tick(1)
            if rtf > 0:
                ahead = (self.world.time - sim0) / rtf - (time.monotonic() - wall0)
                if ahead > 0:
                    time.sleep(ahead)

    def _tick(self, steps):
        world = self.world
        world.step(steps)
        now = world.time
        self._publish_clock()
        self.gripper.process(now, world.pop_gripper_events())
        self.gripper.publish_state(now)
        if now + 1e-9 >= self._next_joints:
            self._next_joints = now + 1.0 / float(self.node_cfg["joint_state_rate"])
            self._publish_robot(now)
        if now + 1e-9 >= self._next_marker:
            self._next_marker = now + 1.0 / float(self.node_cfg["object_marker_rate"])
            if self.marker_pub.get_num_connections():
                self._publish_marker(now)
        if now + 1e-9 >= self._next_camera:
            self._next_camera += 1.0 / float(world.camera_config["rate"])
            if self._next_camera < now:
                self._next_camera = now
            self._publish_camera(now)

    def _publish_clock(self, force=False):
        now = self.world.time
        if force or now - self._last_clock >= 0.004:
            self._last_clock = now
            self.clock_pub.publish(Clock(clock=stamp_of(now)))

    def _publish_robot(self, now):
        stamp = stamp_of(now)
        names, positions, velocities = self.world.joint_state()
        self.joint_pub.publish(
            JointState(
                name=names,
                position=positions,
                velocity=velocities,
                effort=[0.0] * len(names),
                header=_header(stamp, ""),
            )
        )
        transforms = []
        for parent, child, pos, quat in self.world.link_transforms():
            t = TransformStamped()
            t.header = _header(stamp, self.frame if parent == "world" else parent)
            t.child_frame_id = child
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = pos
            r = t.transform.rotation
            r.x, r.y, r.z, r.w = quat
            transforms.append(t)
        self.tf.sendTransform(transforms)

    def _publish_camera(self, now):
        world = self.world
        image_pubs = (self.image_pub, self.info_pub, self.mask_pub, self.points_pub)
        if not any(pub.get_num_connections() for pub in image_pubs):
            if self.state_pub.get_num_connections():
                self._publish_state(world.ground_truth(), stamp_of(now))
            return  # nobody looks: skip rendering (the most expensive part)
        frame = world.render()
        stamp = stamp_of(frame.stamp)
        optical = world.camera_config["frame_id"]
        cam = world.camera
        self.image_pub.publish(_image(_header(stamp, optical), frame.rgb, "rgb8"))
        info = CameraInfo(
            header=_header(stamp, optical),
            height=cam.height,
            width=cam.width,
            distortion_model="plumb_bob",
            D=[0.0] * 5,
        )
        info.K = cam.K().reshape(-1).tolist()
        info.R = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
        info.P = [cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1.0, 0]
        self.info_pub.publish(info)
        self.mask_pub.publish(_image(_header(stamp, optical), frame.mask, "mono8"))
        gt = world.ground_truth(frame)
        pts = TrackedPoints(header=_header(stamp, optical), epoch=self.epoch)
        for (u, v), xyz, vis in zip(gt.pixels, gt.points_cam, gt.visible, strict=False):
            pts.points.append(Point(float(u), float(v), 0.0))
            pts.points_3d.append(Point(*[float(c) for c in xyz]))
            pts.visible.append(bool(vis))
            pts.confidence.append(1.0 if vis else 0.0)
        self.points_pub.publish(pts)
        self._publish_state(gt, stamp)
        self._wait_for_consumer(stamp)

    def _wait_for_consumer(self, stamp):
        """Frame pacing: hold sim time until perception reports this frame done (if it runs)."""
        if self.frame_gate is None or not self._ack_sub.get_num_connections():
            return
        was_engaged = self.frame_gate.engaged
        if not self.frame_gate.wait(stamp.to_sec()) and was_engaged:
            rospy.logwarn(
                "sim_node: no %s for the frame at %.3f s within %.1f s wall: running on without "
                "pacing until the next one",
                self.node_cfg["frame_ack_topic"],
                stamp.to_sec(),
                self.frame_gate.timeout,
            )

    def _publish_marker(self, now):
        """The object's current mesh as a triangle list in the world frame (for rviz)."""
        vertices, faces = self.world.object_surface()
        corners = vertices[faces].reshape(-1, 3)
        if not np.all(np.isfinite(corners)):
            return  # _publish_state already warns about a blown-up simulation
        base = self.world.spec.texture.get("base", [200, 200, 200])
        marker = Marker(header=_header(stamp_of(now), self.frame), ns="sim_object", id=0)
        marker.type, marker.action = Marker.TRIANGLE_LIST, Marker.ADD
        marker.pose.orientation.w = 1.0
        marker.scale.x = marker.scale.y = marker.scale.z = 1.0
        marker.color = ColorRGBA(*(float(c) / 255.0 for c in base), 1.0)
        marker.points = [Point(*xyz) for xyz in corners.tolist()]
        self.marker_pub.publish(marker)

    def _publish_state(self, gt, stamp):
        state = SimObjectState(
            header=_header(stamp, self.frame),
            name=gt.name,
            height_above_table=gt.height_above_table,
            lifted=gt.lifted,
            compression=gt.compression,
            slip=gt.slip,
            in_contact=gt.in_contact,
            peak_squeeze=gt.peak_squeeze,
            damaged=gt.damaged,
        )
        state.pose.position.x, state.pose.position.y, state.pose.position.z = gt.position
        q = state.pose.orientation
        q.x, q.y, q.z, q.w = gt.orientation
        if all(math.isfinite(v) for v in np.concatenate([gt.position, gt.orientation])):
            self.state_pub.publish(state)
        else:
            rospy.logwarn_throttle(
                5.0, "sim_node: object state is not finite (simulation blew up?)"
            )


def _header(stamp, frame_id):
    return Header(stamp=stamp, frame_id=frame_id)


def _image(header, pixels, encoding):
    """sensor_msgs/Image of a uint8 (H, W) or (H, W, C) array, rows packed."""
    pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
    height, width = pixels.shape[:2]
    step = width * (pixels.shape[2] if pixels.ndim == 3 else 1)
    return Image(
        header=header,
        height=height,
        width=width,
        encoding=encoding,
        is_bigendian=0,
        step=step,
        data=pixels.tobytes(),
    )
