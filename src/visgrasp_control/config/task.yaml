# pick_and_place_server parameters (loaded into the node's private namespace).
action_name: /pick_and_place
world_frame: world
hand_frame: panda_hand
hand_pose_source: tf            # tf | joint_states (URDF forward kinematics of robot_description)
arm_ee_offset: 0.0              # [m] the pose sent on names/equilibrium_pose is of the frame this
                                # far along hand_frame's z: 0 for the sim (it takes the hand's pose);
                                # franka's impedance controller moves O_T_EE (robot.launch: 0.1034)
names:
  equilibrium_pose: /equilibrium_pose
  grasp_state: /grasp_controller/state
  tracked_points: /perception/tracked_points
  camera_info: /camera/camera_info         # K of the wrist camera (object centring)
  gripper_ns: /franka_gripper
  joint_states: /joint_states
  perception_start: /perception/start
  perception_stop: /perception/stop
  controller_start: /grasp_controller/start
  controller_stop: /grasp_controller/stop
  controller_reset: /grasp_controller/reset
  controller: /grasp_controller           # its dynamic_reconfigure server (calibration ramps d_min)
  stiffness: /stiffnet/estimate

# World frame, z = table top. pick_pose / place_pose: object footprint on the table.
pick_pose: {position: [0.5, 0.0, 0.0]}
place_pose: {position: [0.5, 0.12, 0.0]}
# Box (world frame) every grasp-point position stays in: a goal's pick / place footprint outside
# ends it with invalid_goal before any motion; a hand target outside (approach, lift, transport,
# retreat) with outside_workspace, the object held and the arm stopped. The Panda reaches ~0.85 m.
workspace: {lower: [0.25, -0.35, -0.02], upper: [0.75, 0.35, 0.5]}
hand_orientation: [0.7071068, 0.7071068, 0.0, 0.0]   # hand z down, fingers along world x (x y z w)
# (fingers along world y: pinched soft balls rolled ~25 deg about the finger axis at lift-off in
# the sim, along x ~4-10 deg; the tracked shape then changes although the object is held)
keep_start_orientation: false
grasp_height: 0.035                       # grasp point above the table [m]
# Per object, for the simulator catalogue's objects. The Franka Hand's palm is 3.5 cm above the
# pad centre: objects grasped above their middle (bottle, can, roll) keep it >= 5 mm above their
# tops at +5 % size (the benchmark's jitter); at 0.105 a bottle 3.4 % taller was pressed by the
# palm, tilted and lost its points. The round ones are held at or below their middle.
grasp_heights: {bottle: 0.117, can: 0.092, lettuce: 0.025, mozzarella: 0.0215, croissant: 0.0175,
                paper_towel_roll: 0.065}
tcp_offset: 0.105                         # used when robot_description lacks tcp_frame
tcp_frame: panda_grasptarget
approach_height: 0.08
center_on_object: true                    # hand moved over the object seen from approach height
                                          # (tracked points triangulated from two views)
center_axes: fingers                      # fingers: only along the finger closing axis, where the
                                          # located point is within ~2 mm; both: also along the
                                          # pads (7-16 mm off towards the wrist camera)
locate_camera_side_bias: 0.0              # [m] located point moved along the pads away from the
                                          # camera's side (it sees the near side; mozzarella
                                          # +8.4 mm); per object: locate_camera_side_biases
max_center_offset: 0.04                   # [m] object seen farther from pick_pose (either mode,
                                          # both axes): object_not_detected
locate_baseline: 0.04                     # [m] hand moved along the finger axis between the views
locate_min_parallax: 0.02                 # [rad] rays meeting at less give no depth
grasp_lift_max: 0.04
lift_height: 0.06
lift_hold: 2.0                            # [s] arm still at lift_height, slip watched, before the
                                          # transport; a slip there is grasped again (regrasp;
                                          # calibration goals: slip_detected); every method holds.
                                          # With 1 s two croissants that slid out late in the lift
                                          # were seen 0.2-0.6 s into the transport. It lasts on
                                          # while the newest frame lacks the object's points
                                          # (at most timeouts.tracks_lost)
place_clearance: 0.004
retreat_height: 0.06
rate_hz: 50.0
position_tolerance: 0.01
grasp_dwell_max: 14.0                     # deformable: arm still while the fingers close
dwell_settle: 0.6
dwell_width_tolerance: 0.0008
dwell_reference: 0.8                      # dwell ends once D >= 0.8 D_ref (squeezed before lifting)
                                          # or the law is held at its max_squeeze floor
rigid_contact_dwell: 7.0                  # [s] rigid: lift paused at gripper contact until the
                                          # grasp goal succeeded, at most this long (a seed-18
                                          # bottle slid out of a lifting hand pressed only by a
                                          # stalled move; in the sim the stop waits for the
                                          # stalled move's 5 s timeout: grasped 5.5 s after contact)
min_converge_lift: 0.015                  # CONVERGED counts after this much slow lift (at
                                          # 5 mm a croissant still lay on the table while the
                                          # pads slid up it, and slid out in the lift or transport)
empty_grasp_width: 0.012                 # closed this far after the grasp: nothing held
min_points: 3
converged_frames: 3
hold_after_converged: true             # law stopped (width held) after convergence
default_d_min: 10.0                       # the paper's D_min
prior_path: ""                            # set by the launch files to config/dmin_prior.json

# [m/s^2] each motion speeds up from rest and slows to rest at this (trapezoidal profile).
# Constant-speed lines stepped: the sim's 80 ms pose filter turned the lift -> transport step
# into ~1.2 m/s^2 (a croissant and a paper towel roll had slid out 0.25-0.5 s into it).
acceleration: 0.25
speeds: {approach: 0.15, descend: 0.06, grasp_lift: 0.005, lift: 0.04, transport: 0.10,
         place: 0.04, retreat: 0.10}
timeouts: {service: 5.0, stiffness: 30.0, gripper: 8.0, perception_start: 30.0, locate: 3.0,
           first_state: 3.0,
           state_stale: 1.5, tracks_lost: 0.5, converge: 6.0, settle: 4.0, homing: 30.0,
           total: 180.0}
# home_before_first_goal: franka_gripper homing (the hand finds its stroke; needed after
# power-on or a finger change) before this server's first goal, and after a failed one;
# robot.launch turns it on (arg home_gripper).
gripper: {open_width: 0.08, open_speed: 0.1, min_width: 0.0, max_width: 0.08,
          home_before_first_goal: false}
slip: {drop: 0.12, frames: 4,              # s_f fall = slip; a held soft ball sags ~7 %, a 1.5 cm slip ~13 %
       behind_d_ratio: 1.5,                # slow lift: s_f < 1 - drop and D > 1.5 D_ref = left behind
       behind_limited_drop: 0.18,          # slow lift at the squeeze floor: s_f < 0.82 = left behind
                                           # (held balls slid into the pads read 0.84-0.88)
       axis_min_share: 0.25,               # held: per image axis, the least shrunk counts
       max_shift: 0.5,                     # lift and its hold: centroid moved > 0.5 x RMS spread
       shift_min_points: 2,                # held, fewer than min_points left: the shift alone on >= 2
       max_swing: 0.3}                     # lift and its hold: one image axis of the points 0.7x
                                           # (or 1/0.7x) = pivoting about the pads; croissants that
                                           # then fell in the transport reached 0.62-0.64, placed
                                           # ones >= 0.74 (stop 29 bags); 0 = off
# Slipped in the slow lift or the lift off the table: open where it is, back down, grasp again
# from open with D_min (the law's reference) x d_min_factor, at most `attempts` times (0: end
# with slip_detected). Grasps after the first use the controller's max_squeeze = max_squeeze
# (0: unchanged; never tighter than the controller's own bound, 0 there = none): a croissant held
# at the first grasp's floor (25 %) was not lifted.
# max_extra_squeeze (deformable): a later grasp closes at most this fraction beyond the narrowest
# width the grasp before measured in its slow lift (controller w_min; a croissant held at 47 mm
# was closed to 23 mm), and min_extra_squeeze: after contact it holds at least this much tighter
# than that width (controller max_contact_width; a croissant's second grasp reached its D_ref
# where it had slipped). The window only moves tighter. attempts 2: croissants held by a second
# grasp at the first window's cap stayed behind or slid out again (3 of 4 croissant failures).
# after_tracks_lost: lost tracks in the grasp phase (dwell, slow lift) and, deformable mode, in
# the lift and lift_hold are grasped again the same way (a can lost in the slow lift was let go;
# a held object keeps its place in the wrist view: a croissant whose points were lost in the lift
# had fallen). Not when perception stopped publishing.
# after_slow_lift_top (deformable): the slow lift reaching grasp_lift_max unconverged is a slip
# while attempts remain (the arm still there, any s_f is steady: croissants left on the table
# with the pads slid off them converged there, and the hand lifted nothing).
regrasp: {attempts: 2, d_min_factor: 1.5, max_squeeze: 0.35, max_extra_squeeze: 0.15,
          min_extra_squeeze: 0.08, after_tracks_lost: true, after_slow_lift_top: true}
# Deformable, width held after convergence: when D there is above d_ratio x D_ref (the slow
# lift dragged the object's surface with the pads and the law opened on it, up to its re-open
# cap), the fingers close back to the narrowest width measured in that slow lift before the fast
# lift, if more than min_gap away (stop 30: croissants that fell in the lift's hold or the
# transport were held 2.7-2.8 mm wider than their narrowest). d_ratio 0 = off.
reclose: {d_ratio: 1.5, min_gap: 0.001, speed: 0.02}
# The grasp benchmark's baselines (grasp_method fixed_width / force; no perception): a close to
# fixed_width, or the hand's grasp action at `force` [N] with +-epsilon [m] (any contact width).
baseline: {fixed_width: 0.045, force: 20.0, epsilon: 0.08, close_speed: 0.05, hold_time: 0.5}
# Calibration trial (the paper's upward trial): the controller's D_min ramps from start_d_min at
# d_min_rate [1/s] while the arm lifts; D over the first `window` frames with s_f steady, after
# min_lift [m] of lift (its own gate, not the grasp's min_converge_lift), is D_min.
calibration: {store_path: ~/.ros/visgrasp/calibration.json, window: 15, max_d_min: 500.0,
              max_relative_spread: 0.25, timeout: 6.0, start_d_min: 0.5, d_min_rate: 1.5,
              ramp_period: 0.2, lift_sf_spread: 0.01, min_lift: 0.005}
