// Deformable and rigid gripper width laws driven by Procrustes shape signals (ROS-free).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "visgrasp_control/procrustes.h"

namespace visgrasp_control {

// Values match visgrasp_msgs/GraspState MODE_*.
enum class GraspMode : std::uint8_t { kDeformable = 0, kRigid = 1 };

const char* modeName(GraspMode mode);
// Accepts "deformable" or "rigid"; returns false otherwise.
bool parseMode(const std::string& text, GraspMode* mode);

// Defaults are the paper's values. Extras (d_filter_tau, sf_filter_tau, max_width_rate, dead_band)
// are off at 0.
struct LawParams {
  GraspMode mode = GraspMode::kDeformable;
  double gamma = 1e4;             // dissimilarity gain Gamma
  double omega = 500.0;           // slip gain Omega of D_ref
  double adaptation_gain = 7e-6;  // lambda [m per unit D per frame]
  double d_min = 10.0;            // calibrated minimal dissimilarity
  double safety_factor = 7.5;     // multiplies d_min
  double sf_min = 0.85;           // rigid: scaling factor at which the width reaches w_min
  double w_min = 0.01;            // [m]
  double w_max = 0.08;            // [m]
  double w_initial = 0.08;        // [m] width before the first law step
  double d_filter_tau = 0.0;      // [s] first-order low-pass on D; 0 = off
  double sf_filter_tau = 0.0;     // [s] first-order low-pass on s_f; 0 = off
  double max_width_rate = 0.0;    // [m/s] width slew limit; 0 = off
  double dead_band = 0.0;         // [m] output changes only by more than this; 0 = off
  double windup_margin = 0.0;     // [m] deformable: never below measured width - margin; 0 = off
  double release_margin = 0.0;    // [m] deformable: never above measured width + margin; 0 = off
  // Deformable contact (the fingers touch the object; starts the bounds below): D low-passed
  // with contact_filter_tau reaches d_min, or earlier contact_fraction x d_min where that is
  // above contact_noise_factor x the mean D of the first contact_baseline_frames frames after
  // G0 (tracking noise; 0 = not measured).
  double contact_fraction = 1.0;
  double contact_noise_factor = 0.0;
  int contact_baseline_frames = 10;
  double contact_filter_tau = 0.0;  // [s]
  // [m] deformable: windup_margin until contact; 0 = off
  double free_windup_margin = 0.0;
  // [m] deformable, after contact: never above the narrowest measured width + this; 0 = off
  double max_reopen = 0.0;
  // [m] deformable, after contact: never above this width; 0 = off (set for a second grasp)
  double max_contact_width = 0.0;
  // deformable, after contact: never below (1 - this) x the measured width at contact (at most
  // max_contact_width where set); 0 = off
  double max_squeeze = 0.0;
  int min_visible_points = 3;            // frames with fewer visible points are rejected
  int converge_window = 15;              // [frames] window of the convergence test
  double converge_sf_tolerance = 0.005;  // max - min of s_f over the window
  double converge_d_tolerance = 0.1;     // |D - D_ref| / D_ref (deformable)
};

// Throws std::invalid_argument whose message names the offending parameter.
void validateParams(const LawParams& params);

// Sets the numeric parameter `key` (names as in numericParamKeys()). Returns false for an unknown
// key; throws std::invalid_argument naming the key for a non-integral value of an int parameter.
bool setNumericParam(LawParams* params, const std::string& key, double value);
double getNumericParam(const LawParams& params, const std::string& key);
const std::vector<std::string>& numericParamKeys();

// The laws themselves (paper equations), without state.
double referenceDissimilarity(const LawParams& params, double scaling_factor);
double deformableWidth(const LawParams& params, double width, double dissimilarity,
                       double scaling_factor);
double rigidWidth(const LawParams& params, double scaling_factor);
double clampWidth(const LawParams& params, double width);

struct ControlOutput {
  FrameError error = FrameError::kOk;
  bool initial = false;        // this frame captured G0
  double dissimilarity = 0.0;  // D (filtered when d_filter_tau > 0)
  double scaling_factor = 1.0;
  double d_ref = 0.0;
  double width = 0.0;  // commanded width; on error the previous one
  int used_points = 0;
  bool converged = false;
  bool squeeze_limited = false;  // deformable law held at a floor (max_squeeze, or w_min after
                                 // contact) this frame
};

// One grasp: the first valid frame sets G0, every later frame runs the selected law.
// process() does not allocate (G0 storage and windows are sized when G0 is captured).
class WidthController {
 public:
  explicit WidthController(const LawParams& params = LawParams());

  // Live re-tuning; keeps G0 and the width. Throws std::invalid_argument (state unchanged).
  void configure(const LawParams& params);
  const LawParams& params() const { return params_; }

  // Forgets G0; the width restarts at `initial_width` (clamped).
  void reset(double initial_width);
  void reset() { reset(params_.w_initial); }

  ControlOutput process(double stamp, const PointView& points);

  // Latest measured finger width [m] for the windup/release margins; NaN = unknown (no limit).
  void setMeasuredWidth(double width) { measured_width_ = width; }

  bool hasInitial() const { return procrustes_.hasInitial(); }
  bool contactSeen() const { return contact_seen_; }
  double width() const { return output_width_; }
  const Procrustes& procrustes() const { return procrustes_; }

 private:
  // reopen_capped / squeeze_limited: this frame the law wanted to open past max_reopen / close
  // past the max_squeeze floor or, after contact, w_min.
  bool updateConvergence(double scaling_factor, double dissimilarity, double d_ref,
                         bool reopen_capped, bool squeeze_limited);
  // Deformable, before contact: feeds one frame's raw D to the contact test; true when it passes.
  bool contactReached(double dissimilarity, double dt);
  void clearContactTest();

  LawParams params_;
  Procrustes procrustes_;
  double law_width_ = 0.0;
  double output_width_ = 0.0;
  double filtered_d_ = 0.0;
  double filtered_sf_ = 1.0;
  double measured_width_ = std::numeric_limits<double>::quiet_NaN();
  // Contact test state: low-passed D, and the sum / count of D over the baseline frames.
  double contact_d_ = 0.0;
  double baseline_d_sum_ = 0.0;
  int baseline_frames_ = 0;
  // Contact seen since G0; narrowest measured width since.
  bool contact_seen_ = false;
  double narrowest_since_contact_ = std::numeric_limits<double>::infinity();
  // Finger width when contact was first seen (measured, else commanded); NaN before contact.
  double contact_width_ = std::numeric_limits<double>::quiet_NaN();
  double last_stamp_ = 0.0;       // last valid frame (for dt)
  double last_seen_stamp_ = 0.0;  // last frame with a usable stamp (for ordering)
  bool have_stamp_ = false;
  std::vector<double> sf_window_;
  int sf_window_fill_ = 0;
  int sf_window_next_ = 0;
};

}  // namespace visgrasp_control
