// ROS-free rules of the Franka Hand client: option limits, safe goal widths, fresh state and the
// rigid-contact stall test (times in seconds of the ROS clock).
#pragma once

#include <deque>
#include <optional>
#include <string>

namespace visgrasp_control {

constexpr double kFrankaHandMaxWidth = 0.08;   // [m] the Franka Hand's stroke
constexpr double kFrankaHandMaxForce = 140.0;  // [N] its peak grasp force (70 N continuous)
constexpr double kMeasurementMaxAge = 1.0;     // [s] joint_states older than this: width unknown
constexpr double kMotionSettle = 0.15;  // [s] joint_states this soon after a goal are ignored

struct FrankaHandOptions {
  double w_min = 0.0;                    // [m] targets are clamped to [w_min, w_max]
  double w_max = 0.08;                   // [m]
  double move_speed = 0.1;               // [m/s]
  double command_dead_band = 0.0;        // [m] skip a goal closer than this to the last one sent
  double goal_timeout = 5.0;             // [s] a goal still running after this is cancelled
  bool rigid_contact_grasp = true;       // rigid mode: switch to a grasp goal at contact
  double contact_tolerance = 0.003;      // [m] measured width above the move target by more
  double contact_stall_time = 0.3;       // [s] ... while it stays within contact_stall_band
  double contact_stall_band = 0.0005;    // [m]
  double contact_near_stall_time = 0.6;  // [s] stalled less than contact_tolerance above it
  double contact_min_goal_age = 1.5;     // [s] stall without prior motion counts only after this
  double grasp_force = 40.0;             // [N]
  double grasp_speed = 0.05;             // [m/s]
  double epsilon_inner = 0.005;          // [m]
  double epsilon_outer = 0.005;          // [m]
};

// Empty when the options are usable on the Franka Hand, else what is wrong with them.
std::string handOptionsError(const FrankaHandOptions& options);

// `width` clamped into the hand's stroke and [w_min, w_max]; nothing when it is not finite.
std::optional<double> safeHandWidth(double width, const FrankaHandOptions& options);

// A finger width stamped `stamp` still describes the hand at `now` (a clock that went back, as
// at a simulator reset, makes it stale too).
bool measurementFresh(double stamp, double now);

struct WidthSample {
  double stamp;  // [s]
  double width;  // [m] sum of the two finger positions
};

// Rigid contact during a move to `target` sent at `goal_sent`: the width where the fingers
// stopped short of it (oldest sample first), or nothing. Far above the target they must rest
// within contact_stall_band for contact_stall_time; just above it, where the hand's own move
// tolerance may stop them too, for the longer contact_near_stall_time. A stall counts once the
// fingers were seen moving after the goal began, or the goal is contact_min_goal_age old.
std::optional<double> stalledContactWidth(const std::deque<WidthSample>& samples, double target,
                                          double goal_sent, double now,
                                          const FrankaHandOptions& options);

}  // namespace visgrasp_control
