#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <optional>

#include "visgrasp_control/franka_hand_rules.h"

namespace vc = visgrasp_control;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// joint_states at the real hand's ~10 Hz from `from` to `to` seconds.
std::deque<vc::WidthSample> track(double from, double to, const std::function<double(double)>& w) {
  std::deque<vc::WidthSample> samples;
  for (int i = 0; from + 0.1 * i <= to + 1e-9; ++i) {
    const double t = from + 0.1 * i;
    samples.push_back({t, w(t)});
  }
  return samples;
}

// The stall test of a move to `target` sent at t = 0, run on the newest sample of `samples`.
std::optional<double> contactAtNewest(const std::deque<vc::WidthSample>& samples, double target,
                                      const vc::FrankaHandOptions& options) {
  return vc::stalledContactWidth(samples, target, 0.0, samples.back().stamp, options);
}

// Closing at 0.1 m/s from 80 mm until something stops the fingers at `stop_width`.
std::function<double(double)> closingOnto(double stop_width) {
  return [stop_width](double t) { return std::max(stop_width, 0.08 - 0.1 * t); };
}

}  // namespace

TEST(SafeHandWidth, RefusesWhatIsNotFinite) {
  const vc::FrankaHandOptions options;
  EXPECT_FALSE(vc::safeHandWidth(kNan, options));
  EXPECT_FALSE(vc::safeHandWidth(kInf, options));
  EXPECT_FALSE(vc::safeHandWidth(-kInf, options));
}

TEST(SafeHandWidth, ClampsIntoTheStrokeAndTheConfiguredRange) {
  vc::FrankaHandOptions options;
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(0.1, options), 0.08);
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(-0.01, options), 0.0);
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(0.042, options), 0.042);
  options.w_min = 0.01;
  options.w_max = 0.06;
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(0.005, options), 0.01);
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(0.07, options), 0.06);
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(0.03, options), 0.03);
  // Options the client would refuse still never give a width outside the stroke.
  options.w_min = -0.02;
  options.w_max = 0.2;
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(0.15, options), 0.08);
  EXPECT_DOUBLE_EQ(*vc::safeHandWidth(-0.01, options), 0.0);
}

TEST(HandOptionsError, DefaultsAreUsable) { EXPECT_EQ(vc::handOptionsError({}), ""); }

TEST(HandOptionsError, NamesEveryBadOption) {
  const auto error_for = [](const std::function<void(vc::FrankaHandOptions&)>& change) {
    vc::FrankaHandOptions options;
    change(options);
    return vc::handOptionsError(options);
  };
  EXPECT_NE(error_for([](auto& o) { o.w_max = 0.1; }).find("w_max = 0.1"), std::string::npos);
  EXPECT_NE(error_for([](auto& o) { o.w_min = 0.08; }).find("w_min"), std::string::npos);
  EXPECT_NE(error_for([](auto& o) { o.grasp_force = 150; }).find("grasp_force"), std::string::npos);
  EXPECT_NE(error_for([](auto& o) { o.grasp_force = kNan; }).find("grasp_force = nan"),
            std::string::npos);
  EXPECT_NE(error_for([](auto& o) { o.move_speed = 0; }).find("move_speed"), std::string::npos);
  EXPECT_NE(error_for([](auto& o) { o.goal_timeout = -1; }).find("goal_timeout"),
            std::string::npos);
  EXPECT_NE(error_for([](auto& o) { o.contact_stall_band = kInf; }).find("contact_stall_band"),
            std::string::npos);
  const std::string two = error_for([](auto& o) {
    o.grasp_speed = 0;
    o.epsilon_inner = -0.001;
  });
  EXPECT_NE(two.find("grasp_speed"), std::string::npos);
  EXPECT_NE(two.find("; epsilon_inner"), std::string::npos);
}

TEST(MeasurementFresh, OnlyUpToItsMaximumAgeAndNotFromTheFuture) {
  EXPECT_TRUE(vc::measurementFresh(10.0, 10.0));
  EXPECT_TRUE(vc::measurementFresh(10.0, 10.0 + vc::kMeasurementMaxAge));
  EXPECT_FALSE(vc::measurementFresh(10.0, 10.1 + vc::kMeasurementMaxAge));
  EXPECT_FALSE(vc::measurementFresh(10.0, 9.0));  // the clock went back
}

TEST(StalledContactWidth, FingersStoppedShortOfTheTargetAreAContact) {
  const vc::FrankaHandOptions options;
  const auto samples = track(0.0, 1.0, closingOnto(0.05));
  const auto contact = contactAtNewest(samples, 0.02, options);
  ASSERT_TRUE(contact);
  EXPECT_DOUBLE_EQ(*contact, 0.05);
}

TEST(StalledContactWidth, MovingFingersAreNoContact) {
  const vc::FrankaHandOptions options;
  const auto samples = track(0.0, 0.5, closingOnto(0.0));
  EXPECT_FALSE(contactAtNewest(samples, 0.02, options));
}

TEST(StalledContactWidth, TheRestMustLastTheStallTime) {
  const vc::FrankaHandOptions options;  // contact_stall_time 0.3 s
  // Stopped at 50 mm from t = 0.3 s, sampled at 0.05, 0.15, ...: at 0.45 s the window back to
  // 0.15 s still holds the closing, at 0.65 s only resting samples (from 0.35 s).
  EXPECT_FALSE(contactAtNewest(track(0.05, 0.45, closingOnto(0.05)), 0.02, options));
  EXPECT_TRUE(contactAtNewest(track(0.05, 0.65, closingOnto(0.05)), 0.02, options));
}

TEST(StalledContactWidth, WithoutMotionSinceTheGoalOnlyAnOldGoalCounts) {
  const vc::FrankaHandOptions options;  // contact_min_goal_age 1.5 s
  // The fingers already rest on the object when the goal is sent (a second close).
  const auto resting = [](double) { return 0.05; };
  EXPECT_FALSE(contactAtNewest(track(0.0, 1.0, resting), 0.02, options));
  EXPECT_TRUE(contactAtNewest(track(0.0, 1.6, resting), 0.02, options));
  // Motion within kMotionSettle of the send is the previous goal's, not this one's.
  const auto settling = [](double t) { return t < vc::kMotionSettle ? 0.06 : 0.05; };
  EXPECT_FALSE(contactAtNewest(track(0.0, 1.0, settling), 0.02, options));
}

TEST(StalledContactWidth, JustAboveTheTargetTheLongerStallTimeApplies) {
  const vc::FrankaHandOptions options;  // tolerance 3 mm, near stall 0.6 s, band 0.5 mm
  const double target = 0.048;
  const auto near = closingOnto(0.0495);  // at rest 1.5 mm above it from t = 0.31 s
  EXPECT_FALSE(contactAtNewest(track(0.0, 0.7, near), target, options));
  const auto contact = contactAtNewest(track(0.0, 1.1, near), target, options);
  ASSERT_TRUE(contact);
  EXPECT_DOUBLE_EQ(*contact, 0.0495);
  // Within two stall bands of the target the move simply arrived.
  EXPECT_FALSE(contactAtNewest(track(0.0, 3.0, closingOnto(0.0488)), target, options));
  vc::FrankaHandOptions no_near = options;
  no_near.contact_near_stall_time = 0.0;
  EXPECT_FALSE(contactAtNewest(track(0.0, 3.0, near), target, no_near));
}

TEST(StalledContactWidth, StaleOrTooFewSamplesAreNoContact) {
  const vc::FrankaHandOptions options;
  const auto samples = track(0.0, 1.0, closingOnto(0.05));
  EXPECT_FALSE(vc::stalledContactWidth(samples, 0.02, 0.0, 2.5, options));  // stale
  EXPECT_FALSE(vc::stalledContactWidth({}, 0.02, 0.0, 1.0, options));
  vc::FrankaHandOptions no_window = options;
  no_window.contact_stall_time = 0.0;  // a window that holds only the newest sample
  EXPECT_FALSE(contactAtNewest(samples, 0.02, no_window));
}
