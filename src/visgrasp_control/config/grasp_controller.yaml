# Grasp controller (visgrasp_control/GraspControllerNodelet). Law values are the paper's; the
# extras that are on are marked below.
# Loaded into the node's private namespace (~); the law/frames/hand keys are live-tunable
# through dynamic_reconfigure.
mode: deformable            # deformable | rigid: used when StartGrasp asks for it or StiffNET is absent
auto_start: false           # arm at startup in `mode` (no StartGrasp call needed)
tracked_points_topic: /perception/tracked_points
points_queue_size: 10       # frames queued when the loop falls behind (older ones are dropped)
use_3d: false               # use points_3d (camera frame, m) instead of pixel points
stiffness_service: /stiffnet/estimate
stiffness_wait: 1.0         # [s] wait for the StiffNET service before falling back to `mode`
gripper_ns: franka_gripper  # move/grasp/homing/stop servers and joint_states live here
rigid_contact_grasp: true
contact_stall_band: 0.0005  # [m]
contact_min_goal_age: 1.5   # [s]

# Law (paper values). Extras on: sf_filter_tau (tracking noise), windup/release margins (hand
# latency), free_windup_margin, max_reopen and max_squeeze (see the controller README).
gamma: 10000.0
omega: 500.0
adaptation_gain: 7.0e-6
d_min: 10.0
safety_factor: 7.5
sf_min: 0.85
w_min: 0.01
w_max: 0.08
w_initial: 0.08
d_filter_tau: 0.0
sf_filter_tau: 1.0          # [s] low-pass on s_f (rigid law, D_ref, convergence); 0 = off (the
                            # paper's law). 1 px tracking noise kept the unfiltered law from ever
                            # converging (s_f range ~3 % vs 0.5 %); see the controller README.
max_width_rate: 0.0
dead_band: 0.0
windup_margin: 0.003        # [m] deformable: command at most this far below the measured width
release_margin: 0.002       # [m] ... and above it (slow to let go: a drop is the worse error).
                            # Both for the Franka Hand's ~1 s latency (the law overshot; 6 mm
                            # steps still made a limit cycle); 0 = off
# Contact (ends free_windup_margin, starts max_reopen and max_squeeze): D low-passed with
# contact_filter_tau reaches d_min, or already contact_fraction x d_min where that is above
# contact_noise_factor x the mean D of the first contact_baseline_frames frames (fingers open).
# At D >= d_min a mozzarella ball was already squeezed 23 %, and max_squeeze counted from there
# let the law reach 38 % (damage at 40 %); with 1 px tracking noise D is ~5 with the fingers open.
contact_fraction: 0.1
contact_noise_factor: 2.0
contact_baseline_frames: 10
contact_filter_tau: 0.15    # [s]
free_windup_margin: 0.006   # [m] windup_margin until contact: closes on the object
                            # 2x faster; an overshoot there squeezes nothing; 0 = off
max_reopen: 0.003           # [m] after contact: at most this above the narrowest measured width
                            # (the law re-opening while the arm lifts let a mozzarella drop)
max_contact_width: 0.0      # [m] after contact never above this; 0 = off (the task sets it for
                            # a grasp after a slip: regrasp/min_extra_squeeze in task.yaml)
max_squeeze: 0.25           # after contact never below 75 % of the width at contact: a slippery
                            # ball the law could not hold at 51 mm was crushed to 37 mm (48 %);
                            # under max_contact_width the floor is at most that cap
min_visible_points: 3
converge_window: 15
converge_sf_tolerance: 0.005
converge_d_tolerance: 0.1

# Frames
watchdog_timeout: 0.5
min_confidence: 0.0

# Hand
move_speed: 0.1
command_dead_band: 0.0
goal_timeout: 5.0
grasp_force: 40.0
grasp_speed: 0.05
epsilon_inner: 0.005
epsilon_outer: 0.005
contact_tolerance: 0.003
contact_stall_time: 0.3
contact_near_stall_time: 0.6  # [s] stalled between 2 x contact_stall_band and contact_tolerance
                              # above the target: the sim's move tolerance is 2 mm, the real
                              # hand's ~1 mm, so such a move stalls too (a seed-18 bottle slid out)
