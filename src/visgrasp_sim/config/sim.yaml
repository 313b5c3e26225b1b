# visgrasp_sim world and node parameters (sim_node loads this into ~ ; keys are overridable).
physics:
  rigid_timestep: 0.0041666666666666666   # 1/240 s
  soft_timestep: 0.0020833333333333333    # 1/480 s (coarser steps buzz or fail picks: README)
  solver_iterations: 50
  gravity: -9.81
robot:
  urdf: franka_panda/panda.urdf           # relative to pybullet_data, or an absolute path
  base_position: [0.0, 0.0, 0.0]
  home_joints: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
  hand_link: panda_hand
  ik_iterations: 60
  joint_force: 200.0                      # [Nm] arm position motors
  gravity_compensation: true              # cancel gravity on the robot links (as franka does)
  position_gain: 0.3
  filter_time_constant: 0.08              # [s] equilibrium pose low-pass (impedance-like)
  max_linear_speed: 0.4                   # [m/s]
  max_angular_speed: 1.5                  # [rad/s]
  workspace: [[0.2, -0.4, 0.0], [0.8, 0.4, 0.8]]   # panda_hand target box (min, max) [m]
fingers:
  stiffness: 2000.0                       # [N/m] per finger spring: near position control, like the
                                          # real hand (300 held soft objects ~8 mm short of the command)
  damping: 16.0                           # [Ns/m]
  max_force: 70.0                         # [N] per finger (Franka Hand continuous force)
  grasp_stiffness: 5000.0                 # [N/m] grasp mode: saturates at the grasp force
  friction: 1.0
  initial_width: 0.08
table:
  center: [0.5, 0.0, -0.01]               # box centre; top surface at z = 0
  half_extents: [0.2, 0.2, 0.01]
  color: [0.55, 0.42, 0.3, 1.0]
  texture: {pattern: wood, base: [150, 110, 75], ink: [110, 75, 45], seed: 3}
  draw: raycast                           # raycast (fills what TinyRenderer leaves empty; frames
                                          # 1.2-1.9x cheaper here) | bullet (TinyRenderer draws it)
render:
  # With the ray-cast table: the hand and fingers, and the object (drawn alone in its pixel
  # window), are layers composited by depth, each redrawn only when its state moved by more than
  # these (one TinyRenderer pass's pixels, up to these tolerances and depth ties where a finger
  # touches the object). false: one TinyRenderer pass per frame.
  layered: true
  finger_tolerance: 2.0e-5                # [m] finger joints (0.04 px at 10 cm, 320x240)
  object_tolerance: 2.0e-5                # [m] object vertices in the camera frame
  rotation_tolerance: 1.0e-3              # [rad] camera rotation in the world (the light's angle)
object:
  position: [0.5, 0.0]                    # on the table, xy
  lift_threshold: 0.02                    # [m] lowest point above the table top
  gt_points: 24                           # ground-truth surface points
  settle_time: 0.25                       # [s] physics before reset returns
  start_hand_offset: 0.0                  # [m] hand above the grasp pose at reset (0 = around it)
gripper:
  timing_model: ideal                     # ideal | franka
  command_latency: 0.8                    # [s] franka model
  state_rate: 0.0                         # [Hz], 0 = 30 (ideal) / 10 (franka)
  stall_timeout: 5.0                      # [s] franka model, blocked move
  min_grasp_force: 30.0                   # [N] franka model
  move_tolerance: 0.002                   # [m]
node:
  equilibrium_pose_topic: /equilibrium_pose
  image_topic: /camera/image_raw
  camera_info_topic: /camera/camera_info
  object_state_topic: /sim/object_state
  gt_points_topic: /sim/gt_points
  gt_mask_topic: /sim/gt_mask
  object_marker_topic: /sim/object_marker   # visualization_msgs/Marker (rviz), when subscribed
  object_marker_rate: 10.0                # [Hz] sim time
  world_frame: world
  joint_state_rate: 100.0                 # [Hz] sim time
  real_time_factor: 0.0                   # 0 = as fast as possible, 1 = pace to wall clock
  # Frame pacing: after each camera frame, wait (wall clock) until perception reports it done on
  # this std_msgs/Header topic, so a slow frame costs no sim time. Only while a publisher is
  # connected; a frame not answered within the timeout turns it off until the next answer.
  frame_ack_topic: /perception/frame_done  # "" = never wait
  frame_ack_timeout: 2.0                  # [s] wall
  start_paused: false
  object: bottle
  seed: 0
