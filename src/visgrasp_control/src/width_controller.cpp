#include "visgrasp_control/width_controller.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace visgrasp_control {

namespace {

[[noreturn]] void reject(const std::string& key, double value, const std::string& rule) {
  std::ostringstream message;
  message << "invalid parameter '" << key << "' = " << value << ": " << rule;
  throw std::invalid_argument(message.str());
}

void requireFinite(const std::string& key, double value) {
  if (!std::isfinite(value)) reject(key, value, "must be finite");
}

void requireNonNegative(const std::string& key, double value) {
  requireFinite(key, value);
  if (value < 0.0) reject(key, value, "must be >= 0");
}

struct NumericField {
  const char* key;
  double LawParams::*real;
  int LawParams::*integer;
};

const NumericField kFields[] = {
    {"gamma", &LawParams::gamma, nullptr},
    {"omega", &LawParams::omega, nullptr},
    {"adaptation_gain", &LawParams::adaptation_gain, nullptr},
    {"d_min", &LawParams::d_min, nullptr},
    {"safety_factor", &LawParams::safety_factor, nullptr},
    {"sf_min", &LawParams::sf_min, nullptr},
    {"w_min", &LawParams::w_min, nullptr},
    {"w_max", &LawParams::w_max, nullptr},
    {"w_initial", &LawParams::w_initial, nullptr},
    {"d_filter_tau", &LawParams::d_filter_tau, nullptr},
    {"sf_filter_tau", &LawParams::sf_filter_tau, nullptr},
    {"max_width_rate", &LawParams::max_width_rate, nullptr},
    {"dead_band", &LawParams::dead_band, nullptr},
    {"windup_margin", &LawParams::windup_margin, nullptr},
    {"release_margin", &LawParams::release_margin, nullptr},
    {"contact_fraction", &LawParams::contact_fraction, nullptr},
    {"contact_noise_factor", &LawParams::contact_noise_factor, nullptr},
    {"contact_baseline_frames", nullptr, &LawParams::contact_baseline_frames},
    {"contact_filter_tau", &LawParams::contact_filter_tau, nullptr},
    {"free_windup_margin", &LawParams::free_windup_margin, nullptr},
    {"max_reopen", &LawParams::max_reopen, nullptr},
    {"max_contact_width", &LawParams::max_contact_width, nullptr},
    {"max_squeeze", &LawParams::max_squeeze, nullptr},
    {"min_visible_points", nullptr, &LawParams::min_visible_points},
    {"converge_window", nullptr, &LawParams::converge_window},
    {"converge_sf_tolerance", &LawParams::converge_sf_tolerance, nullptr},
    {"converge_d_tolerance", &LawParams::converge_d_tolerance, nullptr},
};

const NumericField* findField(const std::string& key) {
  for (const NumericField& field : kFields) {
    if (key == field.key) return &field;
  }
  return nullptr;
}

}  // namespace

const char* modeName(GraspMode mode) { return mode == GraspMode::kRigid ? "rigid" : "deformable"; }

bool parseMode(const std::string& text, GraspMode* mode) {
  if (text == "deformable") {
    *mode = GraspMode::kDeformable;
  } else if (text == "rigid") {
    *mode = GraspMode::kRigid;
  } else {
    return false;
  }
  return true;
}

void validateParams(const LawParams& p) {
  requireFinite("gamma", p.gamma);
  if (p.gamma <= 0.0) reject("gamma", p.gamma, "must be > 0");
  requireNonNegative("omega", p.omega);
  requireNonNegative("adaptation_gain", p.adaptation_gain);
  requireNonNegative("d_min", p.d_min);
  requireNonNegative("safety_factor", p.safety_factor);
  requireFinite("sf_min", p.sf_min);
  if (p.sf_min < 0.0 || p.sf_min >= 1.0) reject("sf_min", p.sf_min, "must be in [0, 1)");
  requireNonNegative("w_min", p.w_min);
  requireFinite("w_max", p.w_max);
  if (p.w_min >= p.w_max) reject("w_min", p.w_min, "must be < w_max");
  requireFinite("w_initial", p.w_initial);
  if (p.w_initial < p.w_min || p.w_initial > p.w_max) {
    reject("w_initial", p.w_initial, "must be in [w_min, w_max]");
  }
  requireNonNegative("d_filter_tau", p.d_filter_tau);
  requireNonNegative("sf_filter_tau", p.sf_filter_tau);
  requireNonNegative("max_width_rate", p.max_width_rate);
  requireNonNegative("dead_band", p.dead_band);
  if (p.dead_band >= p.w_max - p.w_min) reject("dead_band", p.dead_band, "must be < w_max - w_min");
  requireNonNegative("windup_margin", p.windup_margin);
  requireNonNegative("release_margin", p.release_margin);
  requireFinite("contact_fraction", p.contact_fraction);
  if (p.contact_fraction <= 0.0 || p.contact_fraction > 1.0) {
    reject("contact_fraction", p.contact_fraction, "must be in (0, 1]");
  }
  requireNonNegative("contact_noise_factor", p.contact_noise_factor);
  if (p.contact_baseline_frames < 1 || p.contact_baseline_frames > 10000) {
    reject("contact_baseline_frames", p.contact_baseline_frames, "must be in [1, 10000]");
  }
  requireNonNegative("contact_filter_tau", p.contact_filter_tau);
  requireNonNegative("free_windup_margin", p.free_windup_margin);
  requireNonNegative("max_reopen", p.max_reopen);
  requireNonNegative("max_contact_width", p.max_contact_width);
  if (p.max_contact_width > 0.0 && p.max_contact_width <= p.w_min) {
    reject("max_contact_width", p.max_contact_width, "must be 0 (off) or > w_min");
  }
  requireNonNegative("max_squeeze", p.max_squeeze);
  if (p.max_squeeze >= 1.0) reject("max_squeeze", p.max_squeeze, "must be < 1");
  if (p.min_visible_points < Procrustes::kMinPoints) {
    reject("min_visible_points", p.min_visible_points, "must be >= 3");
  }
  if (p.converge_window < 2 || p.converge_window > 100000) {
    reject("converge_window", p.converge_window, "must be in [2, 100000]");
  }
  requireNonNegative("converge_sf_tolerance", p.converge_sf_tolerance);
  requireNonNegative("converge_d_tolerance", p.converge_d_tolerance);
}

bool setNumericParam(LawParams* params, const std::string& key, double value) {
  const NumericField* field = findField(key);
  if (field == nullptr) return false;
  if (field->real != nullptr) {
    params->*(field->real) = value;
  } else {
    if (!std::isfinite(value) || value != std::floor(value) || std::abs(value) > 1e9) {
      reject(key, value, "must be an integer");
    }
    params->*(field->integer) = static_cast<int>(value);
  }
  return true;
}

double getNumericParam(const LawParams& params, const std::string& key) {
  const NumericField* field = findField(key);
  if (field == nullptr) throw std::invalid_argument("unknown parameter '" + key + "'");
  return field->real != nullptr ? params.*(field->real) : params.*(field->integer);
}

const std::vector<std::string>& numericParamKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> all;
    for (const NumericField& field : kFields) all.emplace_back(field.key);
    return all;
  }();
  return keys;
}

double referenceDissimilarity(const LawParams& p, double scaling_factor) {
  return p.d_min * p.safety_factor + p.omega * (1.0 - scaling_factor);
}

double deformableWidth(const LawParams& p, double width, double dissimilarity,
                       double scaling_factor) {
  const double d_ref = referenceDissimilarity(p, scaling_factor);
  return clampWidth(p, width - p.adaptation_gain * (d_ref - dissimilarity));
}

double rigidWidth(const LawParams& p, double scaling_factor) {
  const double w = (scaling_factor - p.sf_min) * (p.w_max - p.w_min) / (1.0 - p.sf_min) + p.w_min;
  return clampWidth(p, w);
}

double clampWidth(const LawParams& p, double width) {
  if (std::isnan(width)) return p.w_min;  // unreachable with finite inputs; never command NaN
  return std::min(std::max(width, p.w_min), p.w_max);
}

WidthController::WidthController(const LawParams& params) {
  validateParams(params);
  params_ = params;
  procrustes_ = Procrustes(params_.gamma, params_.min_visible_points);
  sf_window_.assign(params_.converge_window, 1.0);
  reset(params_.w_initial);
}

void WidthController::configure(const LawParams& params) {
  validateParams(params);
  params_ = params;
  procrustes_.setGamma(params_.gamma);
  procrustes_.setMinVisible(params_.min_visible_points);
  if (static_cast<int>(sf_window_.size()) != params_.converge_window) {
    sf_window_.assign(params_.converge_window, 1.0);
    sf_window_fill_ = 0;
    sf_window_next_ = 0;
  }
  law_width_ = clampWidth(params_, law_width_);
  output_width_ = clampWidth(params_, output_width_);
}

namespace {

// First-order low-pass step toward sample (tau 0: the sample itself).
void lowPass(double* state, double sample, double dt, double tau) {
  *state = tau > 0.0 ? *state + dt / (tau + dt) * (sample - *state) : sample;
}

}  // namespace

void WidthController::reset(double initial_width) {
  procrustes_.clear();
  const double start = std::isfinite(initial_width) ? initial_width : params_.w_initial;
  law_width_ = clampWidth(params_, start);
  output_width_ = law_width_;
  filtered_d_ = 0.0;
  filtered_sf_ = 1.0;
  clearContactTest();
  contact_seen_ = false;
  narrowest_since_contact_ = std::numeric_limits<double>::infinity();
  contact_width_ = std::numeric_limits<double>::quiet_NaN();
  have_stamp_ = false;
  sf_window_fill_ = 0;
  sf_window_next_ = 0;
}

bool WidthController::updateConvergence(double scaling_factor, double dissimilarity, double d_ref,
                                        bool reopen_capped, bool squeeze_limited) {
  const int size = static_cast<int>(sf_window_.size());
  sf_window_[sf_window_next_] = scaling_factor;
  sf_window_next_ = (sf_window_next_ + 1) % size;
  sf_window_fill_ = std::min(sf_window_fill_ + 1, size);
  if (sf_window_fill_ < size) return false;
  const auto [lo, hi] = std::minmax_element(sf_window_.begin(), sf_window_.end());
  if (*hi - *lo > params_.converge_sf_tolerance) return false;
  if (params_.mode == GraspMode::kRigid) return true;
  // Pinned at the re-open cap with D above D_ref: the law can do no more, the grasp is settled.
  if (reopen_capped && dissimilarity > d_ref) return true;
  // Held at the squeeze floor with D below D_ref and s_f steady: squeezing more is not allowed.
  if (squeeze_limited && dissimilarity < d_ref) return true;
  return std::abs(dissimilarity - d_ref) <=
         params_.converge_d_tolerance * std::max(std::abs(d_ref), 1e-12);
}

void WidthController::clearContactTest() {
  contact_d_ = 0.0;
  baseline_d_sum_ = 0.0;
  baseline_frames_ = 0;
}

bool WidthController::contactReached(double dissimilarity, double dt) {
  lowPass(&contact_d_, dissimilarity, dt, params_.contact_filter_tau);
  // The first frames after G0 (fingers open) measure the tracking noise's share of D.
  if (baseline_frames_ < params_.contact_baseline_frames) {
    baseline_d_sum_ += dissimilarity;
    ++baseline_frames_;
  }
  // Never later than at d_min; below it only once D stands out of the noise.
  double threshold = params_.d_min;
  if (params_.contact_noise_factor <= 0.0) {
    threshold *= params_.contact_fraction;
  } else if (baseline_frames_ >= params_.contact_baseline_frames) {
    const double noise = params_.contact_noise_factor * baseline_d_sum_ / baseline_frames_;
    threshold = std::min(threshold, std::max(params_.contact_fraction * params_.d_min, noise));
  }
  return contact_d_ >= threshold;
}

ControlOutput WidthController::process(double stamp, const PointView& points) {
  ControlOutput out;
  out.width = output_width_;
  out.dissimilarity = filtered_d_;
  if (!std::isfinite(stamp)) {
    out.error = FrameError::kNonFinite;
    return out;
  }

  if (!procrustes_.hasInitial()) {
    out.error = procrustes_.setInitial(points);
    if (out.error != FrameError::kOk) return out;
    last_stamp_ = stamp;
    last_seen_stamp_ = stamp;
    have_stamp_ = true;
    filtered_d_ = 0.0;
    filtered_sf_ = 1.0;
    clearContactTest();
    sf_window_fill_ = 0;
    sf_window_next_ = 0;
    out.initial = true;
    out.dissimilarity = 0.0;
    out.scaling_factor = 1.0;
    out.d_ref = referenceDissimilarity(params_, 1.0);
    out.used_points = points.count;
    out.converged = updateConvergence(1.0, 0.0, out.d_ref, false, false);
    return out;
  }

  if (have_stamp_ && !(stamp > last_seen_stamp_)) {
    out.error = FrameError::kStaleStamp;
    return out;
  }
  last_seen_stamp_ = stamp;
  ShapeSignals signals;
  out.error = procrustes_.compare(points, &signals);
  if (out.error != FrameError::kOk) return out;

  const double dt = stamp - last_stamp_;
  last_stamp_ = stamp;
  lowPass(&filtered_d_, signals.dissimilarity, dt, params_.d_filter_tau);
  lowPass(&filtered_sf_, signals.scaling_factor, dt, params_.sf_filter_tau);
  const double d = filtered_d_;
  const double sf = filtered_sf_;
  const double d_ref = referenceDissimilarity(params_, sf);

  bool reopen_capped = false;
  bool squeeze_limited = false;
  if (params_.mode == GraspMode::kDeformable) {
    law_width_ = deformableWidth(params_, law_width_, d, sf);
    if (!contact_seen_ && contactReached(signals.dissimilarity, dt)) {
      contact_seen_ = true;
      contact_width_ = std::isfinite(measured_width_) ? measured_width_ : output_width_;
    }
    // Anti-windup: while the fingers lag (hand latency, object resisting) the law must not run
    // away from them: closing by more than windup_margin, opening (the risky direction, a drop)
    // by more than release_margin. Inactive while the fingers are within the margins. Before
    // contact a closing overshoot squeezes nothing, so free_windup_margin (if set) applies.
    if (std::isfinite(measured_width_)) {
      const double margin = !contact_seen_ && params_.free_windup_margin > 0.0
                                ? params_.free_windup_margin
                                : params_.windup_margin;
      if (margin > 0.0) law_width_ = std::max(law_width_, measured_width_ - margin);
      if (params_.release_margin > 0.0) {
        law_width_ = std::min(law_width_, measured_width_ + params_.release_margin);
      }
      // Re-opening while the arm lifts drops the object (hanging sag raises D too): after
      // contact the law opens at most max_reopen above the narrowest width it reached.
      if (contact_seen_) {
        narrowest_since_contact_ = std::min(narrowest_since_contact_, measured_width_);
        const double cap = narrowest_since_contact_ + params_.max_reopen;
        reopen_capped = params_.max_reopen > 0.0 && law_width_ > cap;
        if (reopen_capped) law_width_ = cap;
      }
    }
    // A grasp after a slip holds tighter than the one that slipped: an absolute cap.
    if (contact_seen_ && params_.max_contact_width > 0.0 &&
        law_width_ > params_.max_contact_width) {
      reopen_capped = true;
      law_width_ = params_.max_contact_width;
    }
    // A soft object that will not follow the hand at this squeeze is not squeezed further (the
    // task regrasps it): the law never closes below (1 - max_squeeze) x the width at contact.
    // Under a cap that floor is at most the cap: a contact seen early (a dropped croissant still
    // rolling moved its points) set it at 46 mm above a 35 mm cap, and the grasp stayed behind.
    if (params_.max_squeeze > 0.0 && std::isfinite(contact_width_)) {
      double floor = (1.0 - params_.max_squeeze) * contact_width_;
      if (params_.max_contact_width > 0.0) floor = std::min(floor, params_.max_contact_width);
      squeeze_limited = law_width_ <= floor;
      law_width_ = std::max(law_width_, floor);
    }
    // After contact w_min is a squeeze floor too (the task raises it for a second grasp).
    if (contact_seen_ && law_width_ <= params_.w_min) squeeze_limited = true;
    law_width_ = clampWidth(params_, law_width_);
  } else {
    law_width_ = rigidWidth(params_, sf);
  }
  double width = law_width_;
  if (params_.max_width_rate > 0.0) {
    const double step = params_.max_width_rate * dt;
    width = std::min(std::max(width, output_width_ - step), output_width_ + step);
    law_width_ = width;
  }
  if (params_.dead_band > 0.0 && std::abs(width - output_width_) < params_.dead_band) {
    width = output_width_;
  }
  output_width_ = clampWidth(params_, width);

  out.dissimilarity = d;
  out.scaling_factor = sf;
  out.d_ref = d_ref;
  out.width = output_width_;
  out.used_points = signals.used_points;
  out.squeeze_limited = squeeze_limited;
  out.converged = updateConvergence(sf, d, d_ref, reopen_capped, squeeze_limited);
  return out;
}

}  // namespace visgrasp_control
