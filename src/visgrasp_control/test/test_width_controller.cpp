#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "visgrasp_control/replay.h"
#include "visgrasp_control/width_controller.h"

namespace vc = visgrasp_control;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The unit square scaled by `s` about the origin: D = 0 and s_f = s against the unit square.
std::vector<double> scaledSquare(double s) { return {0, 0, s, 0, s, s, 0, s}; }

vc::PointView view(const std::vector<double>& coords, int dim = 2) {
  vc::PointView v;
  v.data = coords.data();
  v.count = static_cast<int>(coords.size()) / dim;
  v.dim = dim;
  return v;
}

// Width after frames 1..n, 0.1 s apart, all showing `points`.
double widthAfterFrames(vc::WidthController* c, const std::vector<double>& points, int n) {
  double width = c->width();
  for (int i = 1; i <= n; ++i) width = c->process(0.1 * i, view(points)).width;
  return width;
}

void expectRejected(const vc::LawParams& p, const std::string& key) {
  try {
    vc::validateParams(p);
    ADD_FAILURE() << "accepted invalid " << key;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
  }
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  std::string field;
  while (std::getline(stream, field, ',')) fields.push_back(field);
  return fields;
}

}  // namespace

TEST(Laws, PaperDefaults) {
  const vc::LawParams p;
  EXPECT_EQ(p.mode, vc::GraspMode::kDeformable);
  EXPECT_DOUBLE_EQ(p.gamma, 1e4);
  EXPECT_DOUBLE_EQ(p.d_min, 10.0);
  EXPECT_DOUBLE_EQ(p.safety_factor, 7.5);
  EXPECT_DOUBLE_EQ(p.omega, 500.0);
  EXPECT_DOUBLE_EQ(p.adaptation_gain, 7e-6);
  EXPECT_DOUBLE_EQ(p.sf_min, 0.85);
  EXPECT_DOUBLE_EQ(p.w_max, 0.08);
  EXPECT_DOUBLE_EQ(p.w_min, 0.01);
  EXPECT_EQ(p.d_filter_tau, 0.0);
  EXPECT_EQ(p.sf_filter_tau, 0.0);
  EXPECT_EQ(p.max_width_rate, 0.0);
  EXPECT_EQ(p.dead_band, 0.0);
  EXPECT_EQ(p.windup_margin, 0.0);
  EXPECT_EQ(p.release_margin, 0.0);
  EXPECT_EQ(p.free_windup_margin, 0.0);
  EXPECT_EQ(p.contact_fraction, 1.0);  // contact at D >= d_min
  EXPECT_EQ(p.contact_noise_factor, 0.0);
  EXPECT_EQ(p.contact_filter_tau, 0.0);
  EXPECT_EQ(p.max_reopen, 0.0);
  EXPECT_EQ(p.max_contact_width, 0.0);
  EXPECT_EQ(p.max_squeeze, 0.0);
  EXPECT_NO_THROW(vc::validateParams(p));
}

TEST(Laws, DeformableHandComputed) {
  const vc::LawParams p;
  // D_ref = 10 * 7.5 + 500 (1 - 0.9) = 125; W = 0.05 - 7e-6 (125 - 30) = 0.049335.
  EXPECT_DOUBLE_EQ(vc::referenceDissimilarity(p, 0.9), 125.0);
  EXPECT_NEAR(vc::deformableWidth(p, 0.05, 30.0, 0.9), 0.049335, 1e-15);
  // D above D_ref opens: 0.03 - 7e-6 (75 - 175) = 0.0307.
  EXPECT_NEAR(vc::deformableWidth(p, 0.03, 175.0, 1.0), 0.0307, 1e-15);
  EXPECT_DOUBLE_EQ(vc::deformableWidth(p, 0.0101, 0.0, 0.5), 0.01);  // clamped low
  EXPECT_DOUBLE_EQ(vc::deformableWidth(p, 0.0799, 1e6, 1.0), 0.08);  // clamped high
}

TEST(Laws, RigidHandComputed) {
  const vc::LawParams p;
  // (0.925 - 0.85) (0.08 - 0.01) / 0.15 + 0.01 = 0.045.
  EXPECT_NEAR(vc::rigidWidth(p, 0.925), 0.045, 1e-15);
  EXPECT_DOUBLE_EQ(vc::rigidWidth(p, 1.0), 0.08);
  EXPECT_DOUBLE_EQ(vc::rigidWidth(p, 0.85), 0.01);
  EXPECT_DOUBLE_EQ(vc::rigidWidth(p, 1.3), 0.08);
  EXPECT_DOUBLE_EQ(vc::rigidWidth(p, 0.2), 0.01);
  EXPECT_DOUBLE_EQ(vc::clampWidth(p, kNan), 0.01);
}

TEST(Controller, DeformableSequence) {
  vc::WidthController c;
  auto out = c.process(0.0, view(scaledSquare(1.0)));
  ASSERT_EQ(out.error, vc::FrameError::kOk);
  EXPECT_TRUE(out.initial);
  EXPECT_DOUBLE_EQ(out.width, 0.08);
  EXPECT_DOUBLE_EQ(out.d_ref, 75.0);
  // Pure scaling keeps D = 0: W <- W - 7e-6 (75 + 500 (1 - s)).
  const double scales[] = {1.0, 0.98, 0.95};
  const double expected[] = {0.079475, 0.07888, 0.07818};
  for (int i = 0; i < 3; ++i) {
    out = c.process(0.1 * (i + 1), view(scaledSquare(scales[i])));
    ASSERT_EQ(out.error, vc::FrameError::kOk);
    EXPECT_FALSE(out.initial);
    EXPECT_NEAR(out.dissimilarity, 0.0, 1e-9);
    EXPECT_NEAR(out.scaling_factor, scales[i], 1e-12);
    EXPECT_NEAR(out.width, expected[i], 1e-12) << i;
  }
}

TEST(Controller, DeformableClampsAtWMin) {
  vc::LawParams p;
  p.w_initial = 0.0102;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  for (int i = 1; i < 10; ++i) {
    const auto out = c.process(i, view(scaledSquare(1.0)));
    EXPECT_DOUBLE_EQ(out.width, std::max(0.01, 0.0102 - i * 7e-6 * 75));
    EXPECT_GE(out.width, 0.01);
  }
}

TEST(Controller, RigidSequence) {
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  p.w_initial = 0.06;
  vc::WidthController c(p);
  EXPECT_DOUBLE_EQ(c.process(0.0, view(scaledSquare(1.0))).width, 0.06);
  EXPECT_NEAR(c.process(1.0, view(scaledSquare(0.925))).width, 0.045, 1e-12);
  EXPECT_DOUBLE_EQ(c.process(2.0, view(scaledSquare(0.5))).width, 0.01);
  EXPECT_DOUBLE_EQ(c.process(3.0, view(scaledSquare(1.2))).width, 0.08);
}

TEST(Controller, InvalidFramesHoldWidth) {
  vc::WidthController c;
  c.process(0.0, view(scaledSquare(1.0)));
  const double held = c.process(0.1, view(scaledSquare(0.9))).width;
  auto nan_frame = scaledSquare(0.9);
  nan_frame[3] = kNan;
  const std::vector<double> two = {0, 0, 1, 1};
  const std::vector<double> five = {0, 0, 1, 0, 1, 1, 0, 1, 3, 3};
  const std::vector<double> same = {2, 2, 2, 2, 2, 2, 2, 2};
  const std::vector<double> cube = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  struct Case {
    vc::PointView points;
    double stamp;
    vc::FrameError error;
  };
  const Case cases[] = {
      {view(nan_frame), 0.2, vc::FrameError::kNonFinite},
      {view(two), 0.3, vc::FrameError::kTooFewPoints},
      {view(five), 0.4, vc::FrameError::kCountMismatch},
      {view(same), 0.5, vc::FrameError::kCoincidentPoints},
      {view(cube, 3), 0.6, vc::FrameError::kDimensionMismatch},
      {view(scaledSquare(0.9)), 0.1, vc::FrameError::kStaleStamp},
      {view(scaledSquare(0.9)), 0.05, vc::FrameError::kStaleStamp},
      {view(scaledSquare(0.9)), kNan, vc::FrameError::kNonFinite},
  };
  for (const Case& k : cases) {
    const auto out = c.process(k.stamp, k.points);
    EXPECT_EQ(out.error, k.error) << vc::frameErrorCode(k.error);
    EXPECT_DOUBLE_EQ(out.width, held);
    EXPECT_DOUBLE_EQ(c.width(), held);
  }
  const std::vector<std::uint8_t> hidden = {1, 0, 0, 1};
  auto partly = view(scaledSquare(0.9));
  partly.visible = hidden.data();
  EXPECT_EQ(c.process(0.7, partly).error, vc::FrameError::kTooFewVisible);
  // A valid frame resumes the law from the held width.
  const auto out = c.process(0.8, view(scaledSquare(0.9)));
  EXPECT_EQ(out.error, vc::FrameError::kOk);
  EXPECT_NEAR(out.width, held - 7e-6 * (75 + 500 * 0.1), 1e-12);
}

TEST(Controller, DegenerateInitialGridWaitsForValidOne) {
  vc::WidthController c;
  const std::vector<double> same = {2, 2, 2, 2, 2, 2};
  const auto bad = c.process(0.0, view(same));
  EXPECT_EQ(bad.error, vc::FrameError::kDegenerateInitial);
  EXPECT_FALSE(c.hasInitial());
  EXPECT_DOUBLE_EQ(bad.width, 0.08);
  EXPECT_TRUE(c.process(0.1, view(scaledSquare(1.0))).initial);
  EXPECT_TRUE(c.hasInitial());
}

TEST(Controller, LowPassOnDissimilarity) {
  vc::LawParams p;
  p.d_filter_tau = 0.1;
  p.w_initial = 0.05;
  vc::WidthController c(p);
  const std::vector<double> g0 = {-1, -1, 1, -1, 1, 1, -1, 1};
  const std::vector<double> gt = {-2, -1, 2, -1, 2, 1, -2, 1};  // D = 1000 (see procrustes test)
  c.process(0.0, view(g0));
  const auto out = c.process(0.1, view(gt));  // alpha = dt / (tau + dt) = 0.5
  EXPECT_NEAR(out.dissimilarity, 500.0, 1e-9);
  const double sf = std::sqrt(20.0 / 8.0);
  EXPECT_NEAR(out.width, 0.05 - 7e-6 * (75 + 500 * (1 - sf) - 500.0), 1e-12);
}

TEST(Controller, LowPassOnScalingFactor) {
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  p.sf_filter_tau = 0.1;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  const auto out = c.process(0.1, view(scaledSquare(0.85)));  // alpha = 0.5: s_f 0.925
  EXPECT_NEAR(out.scaling_factor, 0.925, 1e-12);
  EXPECT_NEAR(out.width, (0.925 - 0.85) * 0.07 / 0.15 + 0.01, 1e-12);
  // A new epoch starts the filter again from 1.
  c.reset(0.08);
  c.process(1.0, view(scaledSquare(1.0)));
  EXPECT_NEAR(c.process(1.1, view(scaledSquare(0.9))).scaling_factor, 0.95, 1e-12);
}

TEST(Controller, FilteredScalingFactorConvergesUnderNoise) {
  // s_f jittering +-1 % around a steady value never passes the 0.005 range test unfiltered.
  for (const double tau : {0.0, 1.0}) {
    vc::LawParams p;
    p.mode = vc::GraspMode::kRigid;
    p.sf_filter_tau = tau;
    vc::WidthController c(p);
    c.process(0.0, view(scaledSquare(1.0)));
    bool converged = false;
    for (int i = 1; i <= 150; ++i) {
      const double scale = 0.95 + (i % 2 == 0 ? 0.01 : -0.01);
      converged = c.process(i / 30.0, view(scaledSquare(scale))).converged || converged;
    }
    EXPECT_EQ(converged, tau > 0.0) << "tau " << tau;
  }
}

TEST(Controller, MaxWidthRate) {
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  p.max_width_rate = 0.01;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  EXPECT_NEAR(c.process(0.1, view(scaledSquare(0.85))).width, 0.079, 1e-12);
  EXPECT_NEAR(c.process(0.3, view(scaledSquare(0.85))).width, 0.077, 1e-12);
}

TEST(Controller, WindupMarginLimitsCommandBelowMeasuredWidth) {
  vc::LawParams p;  // deformable; D = 0 and s_f = 1: the law closes 7e-6 * 75 m per frame
  p.windup_margin = 0.002;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.078);  // fingers stuck at 0.078 m
  // The paper's law alone would be at 0.08 - 10 * 5.25e-4.
  EXPECT_NEAR(widthAfterFrames(&c, scaledSquare(1.0), 10), 0.076, 1e-12);
  c.setMeasuredWidth(kNan);  // unknown measurement: no limit
  EXPECT_NEAR(c.process(1.1, view(scaledSquare(1.0))).width, 0.076 - 7e-6 * 75, 1e-12);
}

TEST(Controller, FreeWindupMarginAppliesUntilContact) {
  vc::LawParams p;  // deformable, d_min = 10: contact once D >= 10
  p.windup_margin = 0.002;
  p.free_windup_margin = 0.006;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.078);
  double stamp = 0.0;
  double width = 0.0;
  for (int i = 0; i < 20; ++i) width = c.process(stamp += 0.1, view(scaledSquare(1.0))).width;
  EXPECT_FALSE(c.contactSeen());
  EXPECT_NEAR(width, 0.072, 1e-12);  // D = 0: the free-space margin
  const std::vector<double> squashed = {0, 0, 1, 0, 1, 0.4, 0, 0.4};
  c.process(stamp += 0.1, view(squashed));
  EXPECT_TRUE(c.contactSeen());
  // D back to 0 (the object let go of its shape) keeps the contact margin: latched per grasp.
  for (int i = 0; i < 30; ++i) width = c.process(stamp += 0.1, view(scaledSquare(1.0))).width;
  EXPECT_TRUE(c.contactSeen());
  EXPECT_NEAR(width, 0.076, 1e-12);
  c.reset();
  EXPECT_FALSE(c.contactSeen());
}

TEST(Controller, MaxReopenCapsOpeningAfterContact) {
  vc::LawParams p;  // deformable, D >> D_ref: the paper's law opens every frame
  p.max_reopen = 0.003;
  p.w_initial = 0.05;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  const std::vector<double> squashed = {0, 0, 1, 0, 1, 0.4, 0, 0.4};
  double stamp = 0.0;
  double width = 0.0;
  c.setMeasuredWidth(0.05);
  vc::ControlOutput out;
  for (int i = 0; i < 50; ++i) out = c.process(stamp += 0.1, view(squashed));
  EXPECT_NEAR(out.width, 0.053, 1e-12);
  EXPECT_TRUE(out.converged);  // pinned at the cap, s_f steady: nothing more to do
  c.setMeasuredWidth(0.052);   // fingers opened: the narrowest stays 0.05
  EXPECT_NEAR(c.process(stamp += 0.1, view(squashed)).width, 0.053, 1e-12);
  c.setMeasuredWidth(0.048);  // closed further: the cap follows
  EXPECT_NEAR(c.process(stamp += 0.1, view(squashed)).width, 0.051, 1e-12);
  c.reset(0.05);  // a new grasp forgets the narrowest width
  c.process(stamp += 0.1, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.07);
  for (int i = 0; i < 10; ++i) width = c.process(stamp += 0.1, view(squashed)).width;
  EXPECT_GT(width, 0.06);
}

TEST(Controller, MaxContactWidthCapsTheLawOnlyAfterContact) {
  vc::LawParams p;  // deformable, D >> D_ref once squashed: the paper's law opens every frame
  p.max_contact_width = 0.04;
  p.w_initial = 0.07;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  double stamp = 0.0;
  c.setMeasuredWidth(0.07);
  vc::ControlOutput out = c.process(stamp += 0.1, view(scaledSquare(1.0)));
  EXPECT_FALSE(c.contactSeen());
  EXPECT_GT(out.width, 0.06);  // before contact the law closes from open, not to the cap
  const std::vector<double> squashed = {0, 0, 1, 0, 1, 0.4, 0, 0.4};
  out = c.process(stamp += 0.1, view(squashed));
  EXPECT_TRUE(c.contactSeen());
  EXPECT_NEAR(out.width, 0.04, 1e-12);  // the law wants to open; held at the cap
  for (int i = 0; i < 30; ++i) out = c.process(stamp += 0.1, view(squashed));
  EXPECT_NEAR(out.width, 0.04, 1e-12);
  EXPECT_TRUE(out.converged);  // pinned at the cap with D above D_ref and s_f steady
  c.reset(0.07);
  p.max_contact_width = 0.0;  // off: the law opens freely again
  c.configure(p);
  c.process(stamp += 0.1, view(scaledSquare(1.0)));
  for (int i = 0; i < 10; ++i) out = c.process(stamp += 0.1, view(squashed));
  EXPECT_GT(out.width, 0.07);
}

TEST(Controller, MaxSqueezeHoldsTheLawAboveAFractionOfTheContactWidth) {
  vc::LawParams p;  // deformable, D_ref = 75 + 500 (1 - s_f): s_f 0.8 keeps the law closing
  p.max_squeeze = 0.25;
  p.w_initial = 0.07;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  double stamp = 0.0;
  vc::ControlOutput out;
  c.setMeasuredWidth(0.07);
  for (int i = 0; i < 5; ++i) out = c.process(stamp += 0.1, view(scaledSquare(1.0)));
  EXPECT_FALSE(c.contactSeen());  // no contact yet: no floor
  EXPECT_FALSE(out.squeeze_limited);
  c.setMeasuredWidth(0.06);  // the fingers touch at 60 mm: D >= d_min from here
  const std::vector<double> squashed = {0, 0, 1, 0, 1, 0.4, 0, 0.4};  // D = 1000 / ... >= 10
  const std::vector<double> receding = {0, 0, 0.8, 0, 0.8, 0.8, 0, 0.8};
  out = c.process(stamp += 0.1, view(squashed));
  ASSERT_TRUE(c.contactSeen());
  const vc::ControlOutput first = c.process(stamp += 0.1, view(receding));
  EXPECT_GT(first.d_ref, first.dissimilarity);  // the paper's law keeps closing ...
  for (int i = 0; i < 500; ++i) out = c.process(stamp += 0.1, view(receding));
  EXPECT_NEAR(out.width, 0.045, 1e-12);  // ... to 75 % of the contact width, not w_min
  EXPECT_TRUE(out.squeeze_limited);
  EXPECT_TRUE(out.converged);  // held there, s_f steady: the law can do no more
  c.reset(0.07);               // a new grasp measures its own contact width
  c.process(stamp += 0.1, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.04);
  c.process(stamp += 0.1, view(squashed));
  for (int i = 0; i < 500; ++i) out = c.process(stamp += 0.1, view(receding));
  EXPECT_NEAR(out.width, 0.03, 1e-12);
  vc::LawParams off;  // max_squeeze 0: the paper's law closes to w_min
  off.w_initial = 0.07;
  vc::WidthController paper(off);
  paper.process(0.0, view(scaledSquare(1.0)));
  paper.setMeasuredWidth(0.06);
  paper.process(0.1, view(squashed));
  stamp = 0.1;
  for (int i = 0; i < 500; ++i) out = paper.process(stamp += 0.1, view(receding));
  EXPECT_NEAR(out.width, off.w_min, 1e-12);
  EXPECT_TRUE(out.squeeze_limited);  // w_min after contact: the law can close no further
  EXPECT_TRUE(out.converged);
  vc::LawParams raised = off;  // a second grasp's floor: w_min above the paper's 10 mm
  raised.w_min = 0.05;
  vc::WidthController second(raised);
  second.process(0.0, view(scaledSquare(1.0)));
  out = second.process(0.1, view(scaledSquare(1.0)));
  EXPECT_FALSE(out.squeeze_limited);  // no contact yet
  second.setMeasuredWidth(0.06);
  second.process(0.2, view(squashed));
  stamp = 0.2;
  for (int i = 0; i < 500; ++i) out = second.process(stamp += 0.1, view(receding));
  EXPECT_NEAR(out.width, 0.05, 1e-12);
  EXPECT_TRUE(out.squeeze_limited);
}

TEST(Controller, MaxSqueezeFloorStaysAtOrBelowTheContactWidthCap) {
  vc::LawParams p;  // a grasp after a slip: window cap 35 mm, max_squeeze 0.35
  p.max_squeeze = 0.35;
  p.max_contact_width = 0.035;
  p.w_initial = 0.08;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  double stamp = 0.0;
  c.setMeasuredWidth(0.07);  // contact seen early, far wider than the cap
  const std::vector<double> squashed = {0, 0, 1, 0, 1, 0.4, 0, 0.4};
  const std::vector<double> receding = {0, 0, 0.8, 0, 0.8, 0.8, 0, 0.8};
  c.process(stamp += 0.1, view(squashed));
  ASSERT_TRUE(c.contactSeen());  // floor from 70 mm alone: 45.5 mm, above the cap
  vc::ControlOutput out;
  for (int i = 0; i < 30; ++i) out = c.process(stamp += 0.1, view(receding));
  EXPECT_NEAR(out.width, 0.035, 1e-12);  // held at the cap, not at 45.5 mm
  EXPECT_TRUE(out.squeeze_limited);
  EXPECT_TRUE(out.converged);
  c.reset(0.08);  // contact at 50 mm: floor 32.5 mm, below the cap, unchanged
  c.process(stamp += 0.1, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.05);
  c.process(stamp += 0.1, view(squashed));
  for (int i = 0; i < 500; ++i) out = c.process(stamp += 0.1, view(receding));
  EXPECT_NEAR(out.width, 0.0325, 1e-12);
  EXPECT_TRUE(out.squeeze_limited);
}

// A rectangle 1 x a whose D against the unit square is `target` (bisection on a).
std::vector<double> rectangleWithDissimilarity(double target) {
  double lo = 0.3;
  double hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    const double a = 0.5 * (lo + hi);
    vc::WidthController probe;
    probe.process(0.0, view(scaledSquare(1.0)));
    const std::vector<double> shape = {0, 0, 1, 0, 1, a, 0, a};
    (probe.process(0.1, view(shape)).dissimilarity > target ? lo : hi) = a;
  }
  return {0, 0, 1, 0, 1, lo, 0, lo};
}

TEST(Controller, ContactIsSeenBelowDMinOnlyAboveTheTrackingNoise) {
  vc::LawParams p;  // d_min 10; contact at D >= 1 where the open-finger frames show D ~ 0
  p.contact_fraction = 0.1;
  p.contact_noise_factor = 2.0;
  p.contact_baseline_frames = 5;
  p.max_squeeze = 0.25;
  p.w_initial = 0.07;
  const std::vector<double> small = rectangleWithDissimilarity(3.0);
  const std::vector<double> larger = rectangleWithDissimilarity(8.0);
  const std::vector<double> past_d_min = rectangleWithDissimilarity(12.0);
  {
    vc::WidthController c(p);
    double stamp = 0.0;
    c.process(stamp, view(scaledSquare(1.0)));
    c.setMeasuredWidth(0.07);
    for (int i = 0; i < 5; ++i) c.process(stamp += 0.1, view(scaledSquare(1.0)));
    EXPECT_FALSE(c.contactSeen());
    c.setMeasuredWidth(0.06);
    EXPECT_NEAR(c.process(stamp += 0.1, view(small)).dissimilarity, 3.0, 1e-6);
    EXPECT_TRUE(c.contactSeen());  // D 3 < d_min: seen at 60 mm
    vc::ControlOutput out;
    for (int i = 0; i < 500; ++i) out = c.process(stamp += 0.1, view(small));
    EXPECT_NEAR(out.width, 0.045, 1e-12);  // max_squeeze from 60 mm
  }
  {
    // Noisy tracking: the open-finger frames alternate D 0 / 6 (mean 3, threshold 6).
    vc::WidthController c(p);
    double stamp = 0.0;
    c.process(stamp, view(scaledSquare(1.0)));
    const std::vector<double> jitter = rectangleWithDissimilarity(6.0);
    for (int i = 0; i < 5; ++i) {
      c.process(stamp += 0.1, view(i % 2 ? jitter : scaledSquare(1.0)));
      EXPECT_FALSE(c.contactSeen()) << i;  // d_min until the noise is measured
    }
    c.process(stamp += 0.1, view(small));
    EXPECT_FALSE(c.contactSeen());  // within the noise
    c.process(stamp += 0.1, view(larger));
    EXPECT_TRUE(c.contactSeen());
  }
  {
    // Noise above d_min / 2: contact at d_min, never later.
    vc::WidthController c(p);
    double stamp = 0.0;
    c.process(stamp, view(scaledSquare(1.0)));
    for (int i = 0; i < 5; ++i) c.process(stamp += 0.1, view(larger));
    c.process(stamp += 0.1, view(larger));
    EXPECT_FALSE(c.contactSeen());
    c.process(stamp += 0.1, view(past_d_min));
    EXPECT_TRUE(c.contactSeen());
  }
  {
    // Low-passed (tau 0.3 s, frames 0.1 s): one frame of D 3 is 0.75 < 1, two are 1.31.
    vc::LawParams filtered = p;
    filtered.contact_filter_tau = 0.3;
    vc::WidthController c(filtered);
    double stamp = 0.0;
    c.process(stamp, view(scaledSquare(1.0)));
    for (int i = 0; i < 5; ++i) c.process(stamp += 0.1, view(scaledSquare(1.0)));
    c.process(stamp += 0.1, view(small));
    EXPECT_FALSE(c.contactSeen());
    for (int i = 0; i < 5; ++i) c.process(stamp += 0.1, view(scaledSquare(1.0)));
    EXPECT_FALSE(c.contactSeen());  // the spike decayed
    c.process(stamp += 0.1, view(small));
    c.process(stamp += 0.1, view(small));
    EXPECT_TRUE(c.contactSeen());
  }
}

TEST(Controller, ReleaseMarginLimitsCommandAboveMeasuredWidth) {
  vc::LawParams p;  // deformable, D_ref = 75: a large D opens the law
  p.release_margin = 0.002;
  p.w_initial = 0.05;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.05);  // fingers lag behind an opening command
  const std::vector<double> squashed = {0, 0, 1, 0, 1, 0.4, 0, 0.4};  // D >> D_ref
  EXPECT_NEAR(widthAfterFrames(&c, squashed, 10), 0.052, 1e-12);
}

TEST(Controller, WindupMarginKeepsPaperLawWhileFingersFollow) {
  vc::LawParams with_margin;
  with_margin.windup_margin = 0.002;
  vc::WidthController limited(with_margin), paper{vc::LawParams()};
  limited.process(0.0, view(scaledSquare(1.0)));
  paper.process(0.0, view(scaledSquare(1.0)));
  for (int i = 1; i <= 20; ++i) {
    limited.setMeasuredWidth(limited.width());  // fingers follow the command
    const double s = 1.0 - 0.002 * i;
    EXPECT_DOUBLE_EQ(limited.process(0.1 * i, view(scaledSquare(s))).width,
                     paper.process(0.1 * i, view(scaledSquare(s))).width);
  }
}

TEST(Controller, WindupMarginIgnoredInRigidMode) {
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  p.windup_margin = 0.001;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  c.setMeasuredWidth(0.08);
  EXPECT_NEAR(c.process(0.1, view(scaledSquare(0.925))).width, 0.045, 1e-12);
}

TEST(Controller, DeadBand) {
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  p.dead_band = 0.005;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  // s_f = 0.9957 -> 0.078 (change 0.002 < dead band): held.
  EXPECT_DOUBLE_EQ(c.process(0.1, view(scaledSquare(1.0 - 0.15 * 0.002 / 0.07))).width, 0.08);
  EXPECT_NEAR(c.process(0.2, view(scaledSquare(0.925))).width, 0.045, 1e-12);
}

TEST(Controller, ConvergenceNeedsSteadyScaleAndReference) {
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  p.converge_window = 3;
  vc::WidthController c(p);
  c.process(0.0, view(scaledSquare(1.0)));
  EXPECT_FALSE(c.process(0.1, view(scaledSquare(0.9))).converged);
  EXPECT_FALSE(c.process(0.2, view(scaledSquare(0.9))).converged);
  EXPECT_TRUE(c.process(0.3, view(scaledSquare(0.9))).converged);
  EXPECT_FALSE(c.process(0.4, view(scaledSquare(0.95))).converged);
  // Deformable: D = 0 is far from D_ref = 75, never converged.
  vc::LawParams d = p;
  d.mode = vc::GraspMode::kDeformable;
  vc::WidthController cd(d);
  for (int i = 0; i < 6; ++i) EXPECT_FALSE(cd.process(i, view(scaledSquare(1.0))).converged);
}

TEST(Controller, ResetAndLiveConfigure) {
  vc::WidthController c;
  c.process(0.0, view(scaledSquare(1.0)));
  c.process(0.1, view(scaledSquare(1.0)));
  vc::LawParams p = c.params();
  p.adaptation_gain = 1e-5;
  c.configure(p);
  EXPECT_TRUE(c.hasInitial());
  EXPECT_NEAR(c.process(0.2, view(scaledSquare(1.0))).width, 0.079475 - 1e-5 * 75, 1e-12);
  vc::LawParams bad = p;
  bad.w_min = 0.09;
  EXPECT_THROW(c.configure(bad), std::invalid_argument);
  EXPECT_DOUBLE_EQ(c.params().adaptation_gain, 1e-5);
  c.reset(0.5);
  EXPECT_FALSE(c.hasInitial());
  EXPECT_DOUBLE_EQ(c.width(), 0.08);  // clamped
  c.reset(kNan);
  EXPECT_DOUBLE_EQ(c.width(), 0.08);  // w_initial
}

TEST(Params, InvalidValuesNameTheParameter) {
  struct Case {
    const char* key;
    double value;
  };
  const Case cases[] = {
      {"gamma", -1.0},
      {"gamma", 0.0},
      {"omega", -500.0},
      {"adaptation_gain", -7e-6},
      {"d_min", -1.0},
      {"safety_factor", -7.5},
      {"sf_min", 1.0},
      {"sf_min", 1.5},
      {"sf_min", -0.1},
      {"w_min", 0.08},
      {"w_min", 0.1},
      {"w_min", -0.01},
      {"w_initial", 0.2},
      {"d_filter_tau", -1.0},
      {"sf_filter_tau", -1.0},
      {"max_width_rate", -0.1},
      {"dead_band", -0.001},
      {"dead_band", 0.07},
      {"windup_margin", -0.001},
      {"release_margin", -0.001},
      {"contact_fraction", 0.0},
      {"contact_fraction", 1.5},
      {"contact_fraction", kNan},
      {"contact_noise_factor", -1.0},
      {"contact_baseline_frames", 0},
      {"contact_filter_tau", -0.1},
      {"free_windup_margin", -0.001},
      {"max_reopen", -0.001},
      {"max_contact_width", -0.001},
      {"max_contact_width", 0.005},
      {"max_contact_width", kNan},
      {"max_squeeze", -0.1},
      {"max_squeeze", 1.0},
      {"max_squeeze", kNan},
      {"min_visible_points", 2},
      {"converge_window", 1},
      {"converge_sf_tolerance", -1},
      {"converge_d_tolerance", -1},
      {"omega", kNan},
      {"w_max", kNan},
  };
  for (const Case& k : cases) {
    vc::LawParams p;
    ASSERT_TRUE(vc::setNumericParam(&p, k.key, k.value)) << k.key;
    expectRejected(p, k.key);
  }
  vc::LawParams p;
  EXPECT_FALSE(vc::setNumericParam(&p, "no_such_key", 1.0));
  EXPECT_THROW(vc::setNumericParam(&p, "converge_window", 2.5), std::invalid_argument);
  EXPECT_THROW(vc::WidthController(vc::LawParams{vc::GraspMode::kRigid, 1e4, 500, 7e-6, 10, 7.5,
                                                 0.85, 0.05, 0.04, 0.05}),
               std::invalid_argument);
  for (const auto& key : vc::numericParamKeys()) {
    EXPECT_TRUE(vc::setNumericParam(&p, key, vc::getNumericParam(p, key))) << key;
  }
}

TEST(Replay, ParsesFramesAndNonFiniteTokens) {
  vc::ReplayFrame f;
  vc::parseFrameLine(R"({"t": 0.5, "points": [[1, 2], [3, 4], [5, 6.5]]})", &f);
  EXPECT_DOUBLE_EQ(f.t, 0.5);
  EXPECT_EQ(f.count, 3);
  EXPECT_EQ(f.dim, 2);
  EXPECT_DOUBLE_EQ(f.coords[5], 6.5);
  vc::parseFrameLine(R"({"t": 1, "points": [[1, NaN, 0], [Infinity, 2, 1], [-Infinity, 0, null]],
                         "visible": [true, false, 1], "note": "NaN"})",
                     &f);
  EXPECT_EQ(f.dim, 3);
  EXPECT_TRUE(std::isnan(f.coords[1]));
  EXPECT_TRUE(std::isinf(f.coords[3]));
  EXPECT_TRUE(std::isnan(f.coords[8]));
  EXPECT_EQ(f.visible, (std::vector<std::uint8_t>{1, 0, 1}));
  vc::parseFrameLine(R"({"t": 2, "points": []})", &f);
  EXPECT_EQ(f.count, 0);
}

TEST(Replay, MalformedLinesThrow) {
  const char* bad[] = {
      "not json",
      "[1, 2]",
      R"({"points": [[1, 2]]})",
      R"({"t": "zero", "points": [[1, 2]]})",
      R"({"t": 0})",
      R"({"t": 0, "points": [[1]]})",
      R"({"t": 0, "points": [[1, 2, 3, 4]]})",
      R"({"t": 0, "points": [[1, 2], [1, 2, 3]]})",
      R"({"t": 0, "points": [["a", 2]]})",
      R"({"t": 0, "points": [[1, 2]], "visible": [true, false]})",
  };
  vc::ReplayFrame f;
  for (const char* line : bad) EXPECT_THROW(vc::parseFrameLine(line, &f), vc::ReplayError) << line;
}

TEST(Replay, ParamsYaml) {
  const auto p = vc::parseLawParamsYaml("mode: rigid\nsf_min: 0.9\nw_max: 0.07\nw_initial: 0.05\n");
  EXPECT_EQ(p.mode, vc::GraspMode::kRigid);
  EXPECT_DOUBLE_EQ(p.sf_min, 0.9);
  EXPECT_DOUBLE_EQ(p.w_max, 0.07);
  EXPECT_DOUBLE_EQ(p.w_initial, 0.05);
  EXPECT_EQ(vc::parseLawParamsYaml("").mode, vc::GraspMode::kDeformable);
  const std::pair<const char*, const char*> bad[] = {
      {"mode: squishy\n", "'mode'"},  {"gamma: abc\n", "'gamma'"},
      {"gammma: 1\n", "'gammma'"},    {"sf_min: 1.0\n", "'sf_min'"},
      {"w_min: 0.09\n", "'w_min'"},   {"w_max: 0.07\n", "'w_initial'"},
      {"omega: [1, 2]\n", "'omega'"}, {"- 1\n- 2\n", "mapping"},
      {"gamma: {\n", "YAML"},
  };
  for (const auto& [text, needle] : bad) {
    try {
      vc::parseLawParamsYaml(text);
      ADD_FAILURE() << "accepted " << text;
    } catch (const vc::ReplayError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
}

TEST(Replay, RunsRowsPerLine) {
  std::istringstream in(
      "{\"t\": 0, \"points\": [[0,0],[1,0],[1,1],[0,1]]}\n"
      "{\"t\": 0.1, \"points\": [[0,0],[0.9,0],[0.9,0.9],[0,0.9]]}\n"
      "{\"t\": 0.2, \"points\": [[0,0],[1,0]]}\n"
      "{\"t\": 0.3, \"points\": [[0,0],[NaN,0],[1,1],[0,1]]}\n");
  std::ostringstream out;
  vc::LawParams p;
  p.mode = vc::GraspMode::kRigid;
  EXPECT_EQ(vc::runReplay(in, out, p), 4u);
  std::istringstream rows(out.str());
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line, "t,dissimilarity,scaling_factor,d_ref,width,mode,status");
  std::getline(rows, line);
  EXPECT_EQ(line, "0,0,1,75,0.080000000000000002,rigid,ok");
  std::getline(rows, line);
  const auto fields = split(line);
  ASSERT_EQ(fields.size(), 7u);
  EXPECT_EQ(fields[6], "ok");
  EXPECT_NEAR(std::stod(fields[2]), 0.9, 1e-12);
  EXPECT_NEAR(std::stod(fields[4]), 0.01 + 0.05 / 0.15 * 0.07, 1e-12);
  const std::string width = fields[4];
  std::getline(rows, line);
  EXPECT_EQ(line, "0.20000000000000001,nan,nan,nan," + width + ",rigid,too_few_points");
  std::getline(rows, line);
  EXPECT_EQ(line, "0.29999999999999999,nan,nan,nan," + width + ",rigid,non_finite");
}

TEST(Replay, MalformedInputNamesLine) {
  vc::LawParams p;
  std::istringstream in("{\"t\": 0, \"points\": [[0,0],[1,0],[1,1]]}\n{\"t\": 1, oops}\n");
  std::ostringstream out;
  try {
    vc::runReplay(in, out, p);
    ADD_FAILURE();
  } catch (const vc::ReplayError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("line 2:", 0), 0u) << e.what();
  }
  std::istringstream empty("");
  EXPECT_THROW(vc::runReplay(empty, out, p), vc::ReplayError);
  std::istringstream blank("{\"t\": 0, \"points\": [[0,0],[1,0],[1,1]]}\n\n");
  EXPECT_THROW(vc::runReplay(blank, out, p), vc::ReplayError);
}
