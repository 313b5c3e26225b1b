#include "visgrasp_control/franka_hand_rules.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace visgrasp_control {

std::string handOptionsError(const FrankaHandOptions& o) {
  std::ostringstream out;
  const auto check = [&out](const char* name, double value, bool ok, const char* expected) {
    if (!(std::isfinite(value) && ok))
      out << (out.tellp() > 0 ? "; " : "") << name << " = " << value << " " << expected;
  };
  check("w_min", o.w_min, o.w_min >= 0.0 && o.w_min < o.w_max, "must be in [0, w_max)");
  check("w_max", o.w_max, o.w_max > 0.0 && o.w_max <= kFrankaHandMaxWidth,
        "must be in (0, 0.08] m (the Franka Hand's stroke)");
  check("move_speed", o.move_speed, o.move_speed > 0.0, "must be > 0");
  check("grasp_speed", o.grasp_speed, o.grasp_speed > 0.0, "must be > 0");
  check("grasp_force", o.grasp_force, o.grasp_force >= 0.0 && o.grasp_force <= kFrankaHandMaxForce,
        "must be in [0, 140] N");
  check("goal_timeout", o.goal_timeout, o.goal_timeout > 0.0, "must be > 0");
  check("command_dead_band", o.command_dead_band, o.command_dead_band >= 0.0, "must be >= 0");
  check("epsilon_inner", o.epsilon_inner, o.epsilon_inner >= 0.0, "must be >= 0");
  check("epsilon_outer", o.epsilon_outer, o.epsilon_outer >= 0.0, "must be >= 0");
  check("contact_tolerance", o.contact_tolerance, o.contact_tolerance >= 0.0, "must be >= 0");
  check("contact_stall_time", o.contact_stall_time, o.contact_stall_time >= 0.0, "must be >= 0");
  check("contact_stall_band", o.contact_stall_band, o.contact_stall_band >= 0.0, "must be >= 0");
  check("contact_near_stall_time", o.contact_near_stall_time, o.contact_near_stall_time >= 0.0,
        "must be >= 0");
  check("contact_min_goal_age", o.contact_min_goal_age, o.contact_min_goal_age >= 0.0,
        "must be >= 0");
  return out.str();
}

std::optional<double> safeHandWidth(double width, const FrankaHandOptions& options) {
  if (!std::isfinite(width)) return std::nullopt;
  const double lo = std::max(0.0, options.w_min);
  const double hi = std::min(kFrankaHandMaxWidth, options.w_max);
  return std::min(std::max(width, lo), hi);
}

bool measurementFresh(double stamp, double now) {
  const double age = now - stamp;
  return age >= 0.0 && age <= kMeasurementMaxAge;
}

std::optional<double> stalledContactWidth(const std::deque<WidthSample>& samples, double target,
                                          double goal_sent, double now,
                                          const FrankaHandOptions& options) {
  if (samples.empty() || !measurementFresh(samples.back().stamp, now)) return std::nullopt;
  const WidthSample& latest = samples.back();
  const double gap = latest.width - target;
  double stall_time = options.contact_stall_time;
  if (gap <= options.contact_tolerance) {
    if (options.contact_near_stall_time <= 0.0 || gap <= 2.0 * options.contact_stall_band) {
      return std::nullopt;
    }
    stall_time = std::max(stall_time, options.contact_near_stall_time);
  }
  if (latest.stamp - goal_sent < stall_time) return std::nullopt;
  const double window_start = latest.stamp - stall_time;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  int count = 0;
  for (auto it = samples.rbegin(); it != samples.rend() && it->stamp >= window_start; ++it) {
    lo = std::min(lo, it->width);
    hi = std::max(hi, it->width);
    ++count;
  }
  if (count < 2 || hi - lo > options.contact_stall_band) return std::nullopt;
  // Samples right after the send may still show the previous goal's motion, and the hand may
  // wait before it moves.
  double widest_since = -std::numeric_limits<double>::infinity();
  for (const WidthSample& sample : samples) {
    if (sample.stamp >= goal_sent + kMotionSettle)
      widest_since = std::max(widest_since, sample.width);
  }
  const bool moved = widest_since - latest.width > 2.0 * options.contact_stall_band;
  if (!moved && now - goal_sent < options.contact_min_goal_age) return std::nullopt;
  return latest.width;
}

}  // namespace visgrasp_control
