// GraspControllerNodelet: TrackedPoints -> Procrustes signals -> width law -> Franka Hand.
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <visgrasp_control/GraspControllerConfig.h>
#include <visgrasp_msgs/EstimateStiffness.h>
#include <visgrasp_msgs/GraspState.h>
#include <visgrasp_msgs/StartGrasp.h>
#include <visgrasp_msgs/TrackedPoints.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "visgrasp_control/franka_hand_client.h"
#include "visgrasp_control/width_controller.h"

namespace visgrasp_control {

namespace {

using Config = visgrasp_control::GraspControllerConfig;
using visgrasp_msgs::GraspState;

constexpr std::size_t kLatencyWindow = 8192;

// Receipt-to-publish latencies [s] in a fixed ring.
class LatencyStats {
 public:
  LatencyStats() : samples_(kLatencyWindow, 0.0) {}
  void add(double seconds) {
    samples_[next_] = seconds;
    next_ = (next_ + 1) % samples_.size();
    count_ = std::min(count_ + 1, samples_.size());
  }
  void clear() { next_ = count_ = 0; }
  std::size_t count() const { return count_; }
  // Percentiles p in [0, 1] of the stored samples.
  std::vector<double> percentiles(const std::vector<double>& ps) const {
    std::vector<double> sorted(samples_.begin(), samples_.begin() + count_);
    std::sort(sorted.begin(), sorted.end());
    std::vector<double> out;
    for (double p : ps) {
      out.push_back(sorted.empty()
                        ? 0.0
                        : sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(
                                                                 p * (sorted.size() - 1) + 0.5))]);
    }
    return out;
  }

 private:
  std::vector<double> samples_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

LawParams lawFromConfig(const Config& c, GraspMode mode) {
  LawParams p;
  p.mode = mode;
  p.gamma = c.gamma;
  p.omega = c.omega;
  p.adaptation_gain = c.adaptation_gain;
  p.d_min = c.d_min;
  p.safety_factor = c.safety_factor;
  p.sf_min = c.sf_min;
  p.w_min = c.w_min;
  p.w_max = c.w_max;
  p.w_initial = c.w_initial;
  p.d_filter_tau = c.d_filter_tau;
  p.sf_filter_tau = c.sf_filter_tau;
  p.max_width_rate = c.max_width_rate;
  p.dead_band = c.dead_band;
  p.windup_margin = c.windup_margin;
  p.release_margin = c.release_margin;
  p.contact_fraction = c.contact_fraction;
  p.contact_noise_factor = c.contact_noise_factor;
  p.contact_baseline_frames = c.contact_baseline_frames;
  p.contact_filter_tau = c.contact_filter_tau;
  p.free_windup_margin = c.free_windup_margin;
  p.max_reopen = c.max_reopen;
  p.max_contact_width = c.max_contact_width;
  p.max_squeeze = c.max_squeeze;
  p.min_visible_points = c.min_visible_points;
  p.converge_window = c.converge_window;
  p.converge_sf_tolerance = c.converge_sf_tolerance;
  p.converge_d_tolerance = c.converge_d_tolerance;
  return p;
}

using ParamValues =
    std::vector<std::pair<Config::AbstractParamDescriptionConstPtr, XmlRpc::XmlRpcValue>>;

// "a; b": problem texts joined, empty ones left out.
void appendProblem(std::string* problems, const std::string& more) {
  if (more.empty()) return;
  *problems += (problems->empty() ? "" : "; ") + more;
}

// The .cfg's parameters that the parameter server holds (absent ones get the .cfg default).
ParamValues describedServerParams(const ros::NodeHandle& pnh) {
  ParamValues given;
  for (const auto& description : Config::__getParamDescriptions__()) {
    XmlRpc::XmlRpcValue value;
    if (pnh.getParam(description->name, value)) given.emplace_back(description, value);
  }
  return given;
}

// Given values that dynamic_reconfigure would silently replace: of the wrong type (it keeps the
// .cfg default), not finite or outside the .cfg range (it clamps).
std::string serverParamProblems(const ParamValues& given) {
  const Config& lowest = Config::__getMin__();
  const Config& highest = Config::__getMax__();
  std::ostringstream out;
  for (auto [description, value] : given) {
    const bool is_int = value.getType() == XmlRpc::XmlRpcValue::TypeInt;
    const bool is_double = value.getType() == XmlRpc::XmlRpcValue::TypeDouble;
    const bool wants_int = description->type == "int";
    if (!(is_int || (is_double && !wants_int))) {
      out << (out.tellp() > 0 ? "; " : "") << description->name << " is not "
          << (wants_int ? "an integer" : "a number");
      continue;
    }
    const double number = is_int ? static_cast<int>(value) : static_cast<double>(value);
    boost::any lo, hi;
    description->getValue(lowest, lo);
    description->getValue(highest, hi);
    const double min = wants_int ? boost::any_cast<int>(lo) : boost::any_cast<double>(lo);
    const double max = wants_int ? boost::any_cast<int>(hi) : boost::any_cast<double>(hi);
    if (!(std::isfinite(number) && number >= min && number <= max)) {
      out << (out.tellp() > 0 ? "; " : "") << description->name << " = " << number << " outside ["
          << min << ", " << max << "]";
    }
  }
  return out.str();
}

// The node's own parameters (not in the .cfg) of the wrong type, which ros::param would
// silently replace by the default.
std::string nodeParamTypeProblems(const ros::NodeHandle& pnh) {
  using Type = XmlRpc::XmlRpcValue::Type;
  const std::vector<std::pair<const char*, Type>> expected = {
      {"mode", Type::TypeString},
      {"use_3d", Type::TypeBoolean},
      {"stiffness_service", Type::TypeString},
      {"stiffness_wait", Type::TypeDouble},
      {"rigid_contact_grasp", Type::TypeBoolean},
      {"contact_stall_band", Type::TypeDouble},
      {"contact_min_goal_age", Type::TypeDouble},
      {"gripper_ns", Type::TypeString},
      {"tracked_points_topic", Type::TypeString},
      {"auto_start", Type::TypeBoolean},
      {"points_queue_size", Type::TypeInt},
  };
  std::ostringstream out;
  for (const auto& [name, type] : expected) {
    XmlRpc::XmlRpcValue value;
    if (!pnh.getParam(name, value)) continue;
    const bool number_as_int = type == Type::TypeDouble && value.getType() == Type::TypeInt;
    if (value.getType() != type && !number_as_int) {
      const char* wanted = type == Type::TypeString    ? "a string"
                           : type == Type::TypeBoolean ? "true or false"
                           : type == Type::TypeInt     ? "an integer"
                                                       : "a number";
      out << (out.tellp() > 0 ? "; " : "") << name << " is not " << wanted;
    }
  }
  return out.str();
}

const char* phaseName(std::uint8_t phase) {
  switch (phase) {
    case GraspState::PHASE_IDLE:
      return "idle";
    case GraspState::PHASE_WAITING_FOR_POINTS:
      return "waiting_for_points";
    case GraspState::PHASE_GRASPING:
      return "grasping";
    case GraspState::PHASE_CONVERGED:
      return "converged";
    default:
      return "fault";
  }
}

}  // namespace

class GraspControllerNodelet : public nodelet::Nodelet {
 public:
  ~GraspControllerNodelet() override {
    watchdog_timer_.stop();
    diagnostics_timer_.stop();
    points_sub_.shutdown();
    hand_.reset();
  }

 private:
  void onInit() override;
  void pointsCallback(const visgrasp_msgs::TrackedPointsConstPtr& msg);
  void reconfigure(Config& config, std::uint32_t level);
  bool startService(visgrasp_msgs::StartGrasp::Request& req,
                    visgrasp_msgs::StartGrasp::Response& res);
  bool stopService(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool resetService(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  void watchdogCallback(const ros::TimerEvent& event);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  // Fills coords_/visible_ from the message; returns a frame error for malformed visibility.
  FrameError fillPoints(const visgrasp_msgs::TrackedPoints& msg, PointView* view);
  void publishState(const ros::Time& stamp, const ControlOutput* out, const std::string& status,
                    const std::string& fault, std::uint32_t valid_points);
  GraspMode resolveMode(const visgrasp_msgs::StartGrasp::Request& req, std::string* text);
  FrankaHandOptions handOptions(const Config& c) const;
  // Fault on every state message while the startup parameters were bad.
  void noteParameterError(const std::string& error);

  ros::NodeHandle nh_;
  ros::NodeHandle pnh_;
  ros::Subscriber points_sub_;
  ros::Publisher state_pub_;
  ros::ServiceServer start_srv_;
  ros::ServiceServer stop_srv_;
  ros::ServiceServer reset_srv_;
  ros::Timer watchdog_timer_;
  ros::Timer diagnostics_timer_;
  std::unique_ptr<dynamic_reconfigure::Server<Config>> reconfigure_server_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<FrankaHandClient> hand_;

  // Everything below is guarded by mutex_.
  std::mutex mutex_;
  Config config_;
  bool configured_ = false;
  std::string parameter_error_;  // bad startup parameters: never armed until restarted
  WidthController controller_;
  GraspMode default_mode_ = GraspMode::kDeformable;
  GraspMode grasp_mode_ = GraspMode::kDeformable;
  double d_min_override_ = 0.0;
  double grasp_initial_width_ = 0.08;
  bool use_3d_ = false;
  bool armed_ = false;
  std::uint8_t phase_ = GraspState::PHASE_IDLE;
  std::uint32_t epoch_ = 0;
  bool watchdog_tripped_ = false;
  ros::Time last_valid_;
  std::string last_status_ = "idle";
  std::string last_fault_;
  ControlOutput last_output_;
  std::uint64_t frames_ = 0;
  std::uint64_t invalid_frames_ = 0;
  std::vector<double> coords_;
  std::vector<std::uint8_t> visible_;
  LatencyStats latency_;
  std::string stiffness_service_;
  double stiffness_wait_ = 1.0;
  FrankaHandOptions base_hand_options_;
  std::string hand_joint_states_;
};

void GraspControllerNodelet::onInit() {
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();

  std::string mode_name;
  pnh_.param<std::string>("mode", mode_name, "deformable");
  if (!parseMode(mode_name, &default_mode_)) {
    NODELET_ERROR("invalid parameter 'mode' = '%s' (deformable|rigid); using deformable",
                  mode_name.c_str());
    default_mode_ = GraspMode::kDeformable;
  }
  grasp_mode_ = default_mode_;
  pnh_.param("use_3d", use_3d_, false);
  pnh_.param<std::string>("stiffness_service", stiffness_service_, "/stiffnet/estimate");
  pnh_.param("stiffness_wait", stiffness_wait_, 1.0);
  pnh_.param("rigid_contact_grasp", base_hand_options_.rigid_contact_grasp, true);
  pnh_.param("contact_stall_band", base_hand_options_.contact_stall_band, 0.0005);
  pnh_.param("contact_min_goal_age", base_hand_options_.contact_min_goal_age, 1.5);
  std::string gripper_ns;
  pnh_.param<std::string>("gripper_ns", gripper_ns, "franka_gripper");
  std::string points_topic;
  pnh_.param<std::string>("tracked_points_topic", points_topic, "/perception/tracked_points");
  bool auto_start = false;
  pnh_.param("auto_start", auto_start, false);
  int queue_size = 10;
  pnh_.param("points_queue_size", queue_size, 10);
  coords_.reserve(3 * 1024);
  visible_.reserve(1024);

  // The hand client's subscriptions and the services run on the multi-threaded queue; the frame
  // loop owns the single-threaded one, so neither a slow service nor the hand can stall it.
  ros::NodeHandle mt_nh = getMTNodeHandle();
  ros::NodeHandle mt_pnh = getMTPrivateNodeHandle();
  const ParamValues given = describedServerParams(pnh_);
  std::string problems = serverParamProblems(given);
  appendProblem(&problems, nodeParamTypeProblems(pnh_));
  const std::string hand_problems = handOptionsError(base_hand_options_);
  appendProblem(&problems, hand_problems);
  if (!hand_problems.empty()) base_hand_options_ = FrankaHandOptions();
  hand_ =
      std::make_unique<FrankaHandClient>(ros::NodeHandle(mt_nh, gripper_ns), base_hand_options_);
  hand_joint_states_ = ros::NodeHandle(nh_, gripper_ns).resolveName("joint_states");

  state_pub_ = pnh_.advertise<GraspState>("state", 10);
  if (!problems.empty()) {
    std::lock_guard<std::mutex> lock(mutex_);
    noteParameterError("bad parameters: " + problems);
  }
  // dynamic_reconfigure writes back what it read (defaults for values of the wrong type,
  // clamped ones): the given values go back after a rejected start, so a restart finds them.
  reconfigure_server_ = std::make_unique<dynamic_reconfigure::Server<Config>>(pnh_);
  reconfigure_server_->setCallback(
      [this](Config& config, std::uint32_t level) { reconfigure(config, level); });
  bool rejected = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    rejected = !parameter_error_.empty();
  }
  if (rejected) {
    for (const auto& [description, value] : given) pnh_.setParam(description->name, value);
  }

  updater_ = std::make_unique<diagnostic_updater::Updater>(nh_, pnh_, getName());
  updater_->setHardwareID("franka_hand");
  updater_->add("grasp_controller", this, &GraspControllerNodelet::diagnose);

  start_srv_ = mt_pnh.advertiseService("start", &GraspControllerNodelet::startService, this);
  stop_srv_ = mt_pnh.advertiseService("stop", &GraspControllerNodelet::stopService, this);
  reset_srv_ = mt_pnh.advertiseService("reset", &GraspControllerNodelet::resetService, this);

  double watchdog_timeout = 0.5;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    watchdog_timeout = config_.watchdog_timeout;
    if (auto_start && !parameter_error_.empty()) {
      NODELET_ERROR("auto_start refused: %s", parameter_error_.c_str());
    } else if (auto_start) {
      armed_ = true;
      phase_ = GraspState::PHASE_WAITING_FOR_POINTS;
      hand_->setRigid(grasp_mode_ == GraspMode::kRigid);
    }
  }
  watchdog_timer_ = mt_nh.createTimer(ros::Duration(std::max(0.01, watchdog_timeout / 5.0)),
                                      &GraspControllerNodelet::watchdogCallback, this);
  diagnostics_timer_ = mt_nh.createTimer(ros::Duration(0.25),
                                         [this](const ros::TimerEvent&) { updater_->update(); });
  points_sub_ =
      nh_.subscribe(points_topic, std::max(1, queue_size), &GraspControllerNodelet::pointsCallback,
                    this, ros::TransportHints().tcpNoDelay());
  NODELET_INFO("grasp controller: points from %s, gripper %s, mode %s%s",
               nh_.resolveName(points_topic).c_str(), nh_.resolveName(gripper_ns).c_str(),
               modeName(default_mode_), auto_start ? " (auto start)" : "");
}

FrankaHandOptions GraspControllerNodelet::handOptions(const Config& c) const {
  FrankaHandOptions o = base_hand_options_;
  o.w_min = c.w_min;
  o.w_max = c.w_max;
  o.move_speed = c.move_speed;
  o.command_dead_band = c.command_dead_band;
  o.goal_timeout = c.goal_timeout;
  o.grasp_force = c.grasp_force;
  o.grasp_speed = c.grasp_speed;
  o.epsilon_inner = c.epsilon_inner;
  o.epsilon_outer = c.epsilon_outer;
  o.contact_tolerance = c.contact_tolerance;
  o.contact_stall_time = c.contact_stall_time;
  o.contact_near_stall_time = c.contact_near_stall_time;
  return o;
}

void GraspControllerNodelet::noteParameterError(const std::string& error) {
  appendProblem(&parameter_error_, error);
  phase_ = GraspState::PHASE_FAULT;
  last_status_ = "bad_parameters";
  last_fault_ = parameter_error_ + " (fix them and restart; the controller will not arm)";
  NODELET_ERROR("%s", last_fault_.c_str());
}

void GraspControllerNodelet::reconfigure(Config& config, std::uint32_t /*level*/) {
  std::lock_guard<std::mutex> lock(mutex_);
  LawParams params = lawFromConfig(config, grasp_mode_);
  if (d_min_override_ > 0.0) params.d_min = d_min_override_;
  std::string problem = handOptionsError(handOptions(config));
  if (!std::isfinite(config.watchdog_timeout) || !std::isfinite(config.min_confidence)) {
    appendProblem(&problem, "frames values must be finite");
  }
  try {
    validateParams(params);
    if (problem.empty()) {
      // A grasp's start width need not be the configured one.
      LawParams running = params;
      running.w_initial = clampWidth(params, grasp_initial_width_);
      controller_.configure(configured_ ? running : params);
    }
  } catch (const std::invalid_argument& e) {
    appendProblem(&problem, e.what());
  }
  if (!problem.empty()) {
    if (configured_) {
      NODELET_ERROR("rejected reconfiguration: %s", problem.c_str());
      config = config_;  // report the values still in use
      return;
    }
    // Not the .cfg defaults instead: they leave the project's protections (max_squeeze, the
    // windup margins) off. The node stays up, reports the fault and refuses to arm.
    noteParameterError("rejected parameters: " + problem);
    config = Config::__getDefault__();
    params = lawFromConfig(config, grasp_mode_);
    controller_.configure(params);
  }
  config_ = config;
  if (!configured_) {
    grasp_initial_width_ = params.w_initial;
    controller_.reset(params.w_initial);
  }
  configured_ = true;
  if (hand_) hand_->setOptions(handOptions(config_));
  if (watchdog_timer_.isValid()) {
    watchdog_timer_.setPeriod(ros::Duration(std::max(0.01, config_.watchdog_timeout / 5.0)));
  }
}

FrameError GraspControllerNodelet::fillPoints(const visgrasp_msgs::TrackedPoints& msg,
                                              PointView* view) {
  const bool three_d = use_3d_;
  const auto& points = three_d ? msg.points_3d : msg.points;
  const int dim = three_d ? 3 : 2;
  coords_.resize(points.size() * dim);
  for (std::size_t i = 0; i < points.size(); ++i) {
    coords_[i * dim] = points[i].x;
    coords_[i * dim + 1] = points[i].y;
    if (three_d) coords_[i * dim + 2] = points[i].z;
  }
  view->data = coords_.empty() ? nullptr : coords_.data();
  view->count = static_cast<int>(points.size());
  view->dim = dim;
  view->visible = nullptr;
  const bool has_visible = !msg.visible.empty();
  const bool has_confidence = !msg.confidence.empty() && config_.min_confidence > 0.0;
  if ((has_visible && msg.visible.size() != points.size()) ||
      (has_confidence && msg.confidence.size() != points.size())) {
    return FrameError::kCountMismatch;
  }
  if (has_visible || has_confidence) {
    visible_.assign(points.size(), 1);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (has_visible && !msg.visible[i]) visible_[i] = 0;
      if (has_confidence && !(msg.confidence[i] >= config_.min_confidence)) visible_[i] = 0;
    }
    view->visible = visible_.data();
  }
  return FrameError::kOk;
}

void GraspControllerNodelet::pointsCallback(const visgrasp_msgs::TrackedPointsConstPtr& msg) {
  const auto receipt = std::chrono::steady_clock::now();
  std::optional<double> command;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++frames_;
    const ros::Time stamp = msg->header.stamp.isZero() ? ros::Time::now() : msg->header.stamp;
    if (!armed_) {
      publishState(stamp, nullptr, parameter_error_.empty() ? "idle" : last_status_,
                   parameter_error_.empty() ? "" : last_fault_, 0);
    } else {
      if (controller_.hasInitial() && msg->epoch != epoch_) {
        // New track epoch: G0 is re-captured from this frame; the width carries over.
        controller_.reset(controller_.width());
      }
      epoch_ = msg->epoch;
      PointView view;
      ControlOutput out;
      out.width = controller_.width();
      out.error = fillPoints(*msg, &view);
      const std::optional<double> measured = hand_->measuredWidth();
      controller_.setMeasuredWidth(measured ? *measured : std::nan(""));
      // Good points but no fresh finger width: no law step either.
      const bool hand_stale = out.error == FrameError::kOk && !measured;
      if (out.error == FrameError::kOk && !hand_stale)
        out = controller_.process(stamp.toSec(), view);
      const std::string status = hand_stale ? "gripper_state_stale" : frameErrorCode(out.error);
      if (hand_stale) {
        // The windup and re-open bounds need the fingers' width: no law step without it. The
        // points were good (the watchdog watches those).
        last_valid_ = ros::Time::now();
        ++invalid_frames_;
        phase_ = GraspState::PHASE_FAULT;
        std::ostringstream fault;
        fault << "no finger width on " << hand_joint_states_ << " for " << kMeasurementMaxAge
              << " s; holding width";
        last_fault_ = fault.str();
        hand_->hold();
      } else if (out.error == FrameError::kOk) {
        last_valid_ = ros::Time::now();
        watchdog_tripped_ = false;
        phase_ = out.converged ? GraspState::PHASE_CONVERGED : GraspState::PHASE_GRASPING;
        last_fault_.clear();
        command = out.width;
        last_output_ = out;
      } else {
        ++invalid_frames_;
        phase_ = GraspState::PHASE_FAULT;
        last_fault_ = std::string(frameErrorText(out.error)) + "; holding width";
      }
      last_status_ = status;
      const bool stepped = out.error == FrameError::kOk && !hand_stale;
      publishState(stamp, stepped ? &out : nullptr, status, last_fault_,
                   stepped ? out.used_points : 0);
    }
    // Under the lock, so that a stop or reset cannot come between the step and its command.
    // Non-blocking: the client only stores the latest target.
    if (command) hand_->command(*command);
  }
  const double latency =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - receipt).count();
  std::lock_guard<std::mutex> lock(mutex_);
  latency_.add(latency);
}

void GraspControllerNodelet::publishState(const ros::Time& stamp, const ControlOutput* out,
                                          const std::string& status, const std::string& fault,
                                          std::uint32_t valid_points) {
  auto state = boost::make_shared<GraspState>();
  state->header.stamp = stamp;
  state->mode =
      grasp_mode_ == GraspMode::kRigid ? GraspState::MODE_RIGID : GraspState::MODE_DEFORMABLE;
  state->phase = phase_;
  state->epoch = epoch_;
  state->valid_points = valid_points;
  // On an invalid frame the last valid signals are reported beside the fault.
  const ControlOutput& shown = out != nullptr ? *out : last_output_;
  const bool have_signals = armed_ && controller_.hasInitial();
  state->dissimilarity = have_signals ? shown.dissimilarity : 0.0;
  state->scaling_factor = have_signals ? shown.scaling_factor : 1.0;
  state->reference_dissimilarity =
      referenceDissimilarity(controller_.params(), have_signals ? shown.scaling_factor : 1.0);
  state->squeeze_limited = have_signals && shown.squeeze_limited;
  state->commanded_width = controller_.width();
  const std::optional<double> measured = hand_->measuredWidth();
  state->measured_width = measured ? *measured : std::nan("");
  state->status = status;
  const HandStatus hand = hand_->status();
  state->gripper_contact = hand.contact;
  state->gripper_grasped = hand.grasped;
  state->fault = fault;
  if (!hand.fault.empty()) {
    state->fault += (state->fault.empty() ? "gripper: " : "; gripper: ") + hand.fault;
  }
  state_pub_.publish(state);
}

GraspMode GraspControllerNodelet::resolveMode(const visgrasp_msgs::StartGrasp::Request& req,
                                              std::string* text) {
  if (req.mode == visgrasp_msgs::StartGrasp::Request::MODE_DEFORMABLE) {
    *text = "deformable (requested)";
    return GraspMode::kDeformable;
  }
  if (req.mode == visgrasp_msgs::StartGrasp::Request::MODE_RIGID) {
    *text = "rigid (requested)";
    return GraspMode::kRigid;
  }
  GraspMode fallback;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fallback = default_mode_;
  }
  if (!ros::service::waitForService(stiffness_service_,
                                    ros::Duration(std::max(0.0, stiffness_wait_)))) {
    *text = std::string(modeName(fallback)) + " (parameter; " + stiffness_service_ + " absent)";
    return fallback;
  }
  visgrasp_msgs::EstimateStiffness srv;
  srv.request.text = req.object_text;
  GraspMode mode;
  if (ros::service::call(stiffness_service_, srv) && srv.response.success &&
      parseMode(srv.response.mode, &mode)) {
    std::ostringstream out;
    out << modeName(mode) << " (StiffNET: " << srv.response.youngs_modulus_gpa << " GPa)";
    *text = out.str();
    return mode;
  }
  *text = std::string(modeName(fallback)) +
          " (parameter; StiffNET failed: " + srv.response.message + ")";
  return fallback;
}

bool GraspControllerNodelet::startService(visgrasp_msgs::StartGrasp::Request& req,
                                          visgrasp_msgs::StartGrasp::Response& res) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!parameter_error_.empty()) {
      res.success = false;
      res.message = "not armed: " + last_fault_;
      return true;
    }
  }
  if (req.mode > visgrasp_msgs::StartGrasp::Request::MODE_RIGID) {
    res.success = false;
    res.message = "invalid mode " + std::to_string(req.mode);
    return true;
  }
  if (!std::isfinite(req.d_min) || !std::isfinite(req.initial_width)) {
    res.success = false;
    res.message = "d_min and initial_width must be finite";
    return true;
  }
  std::string mode_text;
  const GraspMode mode = resolveMode(req, &mode_text);  // may wait on StiffNET: not under lock
  const std::optional<double> measured = hand_->measuredWidth();

  std::lock_guard<std::mutex> lock(mutex_);
  LawParams params = lawFromConfig(config_, mode);
  if (req.d_min > 0.0) params.d_min = req.d_min;
  const double initial = req.initial_width > 0.0 ? req.initial_width
                         : measured              ? *measured
                                                 : config_.w_initial;
  params.w_initial = clampWidth(params, initial);
  try {
    controller_.configure(params);
  } catch (const std::invalid_argument& e) {
    res.success = false;
    res.message = e.what();
    return true;
  }
  grasp_mode_ = mode;
  d_min_override_ = req.d_min > 0.0 ? req.d_min : 0.0;
  grasp_initial_width_ = params.w_initial;
  controller_.reset(params.w_initial);
  armed_ = true;
  watchdog_tripped_ = false;
  phase_ = GraspState::PHASE_WAITING_FOR_POINTS;
  last_status_ = "waiting_for_points";
  last_fault_.clear();
  last_output_ = ControlOutput();
  latency_.clear();
  frames_ = 0;
  invalid_frames_ = 0;
  hand_->setRigid(mode == GraspMode::kRigid);
  hand_->resetGrasp();
  res.success = true;
  res.mode = mode == GraspMode::kRigid ? visgrasp_msgs::StartGrasp::Request::MODE_RIGID
                                       : visgrasp_msgs::StartGrasp::Request::MODE_DEFORMABLE;
  std::ostringstream message;
  message << "armed in " << mode_text << " mode from width " << params.w_initial
          << " m; the next TrackedPoints frame sets G0";
  res.message = message.str();
  NODELET_INFO("%s", res.message.c_str());
  return true;
}

bool GraspControllerNodelet::stopService(std_srvs::Trigger::Request&,
                                         std_srvs::Trigger::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_ = false;
  if (parameter_error_.empty()) {
    phase_ = GraspState::PHASE_IDLE;
    last_status_ = "idle";
  }
  hand_->hold();
  res.success = true;
  res.message = "stopped; holding width " + std::to_string(controller_.width()) + " m";
  return true;
}

bool GraspControllerNodelet::resetService(std_srvs::Trigger::Request&,
                                          std_srvs::Trigger::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_ = false;
  if (parameter_error_.empty()) {
    phase_ = GraspState::PHASE_IDLE;
    last_status_ = "idle";
    last_fault_.clear();
  }
  watchdog_tripped_ = false;
  controller_.reset(controller_.width());
  last_output_ = ControlOutput();
  hand_->hold();
  hand_->resetGrasp();
  res.success = true;
  res.message = "reset: initial grid cleared, controller idle";
  return true;
}

void GraspControllerNodelet::watchdogCallback(const ros::TimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!armed_ || !controller_.hasInitial()) return;
  const double silent = (ros::Time::now() - last_valid_).toSec();
  if (silent <= config_.watchdog_timeout) return;
  if (!watchdog_tripped_) {
    NODELET_WARN("no valid points for %.3f s: holding width %.4f m", silent, controller_.width());
    hand_->hold();
  }
  watchdog_tripped_ = true;
  phase_ = GraspState::PHASE_FAULT;
  last_status_ = "watchdog_timeout";
  std::ostringstream fault;
  fault << "no valid points for " << silent << " s (timeout " << config_.watchdog_timeout
        << " s); holding width";
  last_fault_ = fault.str();
  publishState(ros::Time::now(), nullptr, last_status_, last_fault_, 0);
}

void GraspControllerNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const HandStatus hand = hand_->status();
  std::lock_guard<std::mutex> lock(mutex_);
  const std::vector<double> p = latency_.percentiles({0.5, 0.99, 1.0});
  if (phase_ == GraspState::PHASE_FAULT) {
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, last_fault_);
  } else if (!hand.server_connected || !hand.fault.empty()) {
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                 hand.fault.empty() ? "gripper not connected" : hand.fault);
  } else {
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, phaseName(phase_));
  }
  stat.add("phase", phaseName(phase_));
  stat.add("mode", modeName(grasp_mode_));
  stat.add("status", last_status_);
  stat.add("epoch", epoch_);
  stat.add("frames", frames_);
  stat.add("invalid_frames", invalid_frames_);
  stat.add("commanded_width", controller_.width());
  stat.add("latency_samples", latency_.count());
  stat.add("latency_p50_us", p[0] * 1e6);
  stat.add("latency_p99_us", p[1] * 1e6);
  stat.add("latency_max_us", p[2] * 1e6);
  stat.add("gripper_connected", hand.server_connected);
  stat.add("gripper_busy", hand.busy);
  stat.add("gripper_measured_width", hand.has_measurement ? hand.measured_width : std::nan(""));
  stat.add("gripper_goals_sent", hand.goals_sent);
  stat.add("gripper_timeouts", hand.timeouts);
  stat.add("gripper_failures", hand.failures);
  stat.add("gripper_contact", hand.contact);
  stat.add("gripper_grasped", hand.grasped);
  stat.add("gripper_fault", hand.fault);
}

}  // namespace visgrasp_control

PLUGINLIB_EXPORT_CLASS(visgrasp_control::GraspControllerNodelet, nodelet::Nodelet)
