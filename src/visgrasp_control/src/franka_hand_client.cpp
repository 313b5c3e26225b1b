#include "visgrasp_control/franka_hand_client.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace visgrasp_control {

namespace {

constexpr double kSampleHistory = 3.0;  // [s] joint_states kept for the stall test
constexpr std::size_t kMaxSamples = 512;
constexpr auto kWorkerPeriod = std::chrono::milliseconds(10);
constexpr double kStopWait = 1.0;  // [s] longest wait for the stop before a contact grasp
constexpr int kMaxGraspRetries = 3;

std::string describe(const actionlib::SimpleClientGoalState& state) {
  const std::string text = state.getText();
  return text.empty() ? state.toString() : state.toString() + " (" + text + ")";
}

}  // namespace

FrankaHandClient::FrankaHandClient(const ros::NodeHandle& nh, const FrankaHandOptions& options)
    : nh_(nh),
      move_(nh_, "move", false),
      grasp_(nh_, "grasp", false),
      stop_(nh_, "stop", false),
      options_(options) {
  const std::string error = handOptionsError(options);
  if (!error.empty()) throw std::invalid_argument("franka hand options: " + error);
  joint_states_sub_ = nh_.subscribe("joint_states", 10, &FrankaHandClient::jointStatesCallback,
                                    this, ros::TransportHints().tcpNoDelay());
  worker_ = std::thread(&FrankaHandClient::workerLoop, this);
}

FrankaHandClient::~FrankaHandClient() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    running_ = false;
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
  joint_states_sub_.shutdown();
}

bool FrankaHandClient::setOptions(const FrankaHandOptions& options) {
  const std::string error = handOptionsError(options);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error.empty()) {
    status_.fault = "refused hand options: " + error;
    return false;
  }
  options_ = options;
  return true;
}

void FrankaHandClient::setRigid(bool rigid) {
  std::lock_guard<std::mutex> lock(mutex_);
  rigid_ = rigid;
}

bool FrankaHandClient::command(double width) {
  if (!std::isfinite(width)) return false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = safeHandWidth(width, options_);
  }
  wake_.notify_one();
  return true;
}

void FrankaHandClient::hold() {
  std::lock_guard<std::mutex> lock(mutex_);
  pending_.reset();
  ++generation_;
}

void FrankaHandClient::resetGrasp() {
  std::lock_guard<std::mutex> lock(mutex_);
  reset_requested_ = true;
  ++generation_;
  status_.contact = false;
  status_.grasped = false;
}

bool FrankaHandClient::measurementFresh() const {
  return !samples_.empty() &&
         visgrasp_control::measurementFresh(samples_.back().stamp, ros::Time::now().toSec());
}

HandStatus FrankaHandClient::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  HandStatus status = status_;
  status.has_measurement = measurementFresh();
  return status;
}

std::optional<double> FrankaHandClient::measuredWidth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!measurementFresh()) return std::nullopt;
  return status_.measured_width;
}

bool FrankaHandClient::cancelledSince(std::uint64_t generation) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return generation_ != generation;
}

void FrankaHandClient::jointStatesCallback(const sensor_msgs::JointStateConstPtr& msg) {
  double width = 0.0;
  int fingers = 0;
  if (msg->position.size() == 2) {
    width = msg->position[0] + msg->position[1];
    fingers = 2;
  } else {
    for (std::size_t i = 0; i < msg->position.size() && i < msg->name.size(); ++i) {
      if (msg->name[i].find("finger_joint") != std::string::npos) {
        width += msg->position[i];
        ++fingers;
      }
    }
  }
  if (fingers != 2 || !std::isfinite(width)) return;
  const double now = ros::Time::now().toSec();
  std::lock_guard<std::mutex> lock(mutex_);
  if (!samples_.empty() && now < samples_.back().stamp) samples_.clear();  // the clock went back
  samples_.push_back({now, width});
  while (samples_.size() > kMaxSamples ||
         (samples_.size() > 1 && now - samples_.front().stamp > kSampleHistory)) {
    samples_.pop_front();
  }
  status_.has_measurement = true;
  status_.measured_width = width;
}

void FrankaHandClient::workerLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (running_) {
    lock.unlock();
    try {
      step();
    } catch (const std::exception& e) {
      setFault(std::string("gripper client error: ") + e.what());
    }
    lock.lock();
    if (!running_) break;
    wake_.wait_for(lock, kWorkerPeriod);
  }
}

void FrankaHandClient::setFault(const std::string& fault) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_.fault = fault;
}

void FrankaHandClient::step() {
  FrankaHandOptions options;
  bool rigid = false;
  bool reset = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    options = options_;
    rigid = rigid_;
    reset = reset_requested_;
    reset_requested_ = false;
  }
  if (reset) {
    grasp_request_.reset();
    grasp_width_.reset();
    grasp_retries_ = 0;
    have_sent_ = false;
    contact_grasps_ = false;  // a move still running from before turns into no grasp
  }

  // actionlib is only ever called from this thread, and never under mutex_.
  const bool connected = move_.isServerConnected();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.server_connected = connected;
    if (!connected) status_.busy = false;
  }
  if (!connected) {
    goal_ = Goal::kNone;
    setFault("gripper action server " + nh_.resolveName("move") + " not connected");
    return;
  }

  if (goal_ != Goal::kNone) checkRunningGoal(options, rigid);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.busy = goal_ != Goal::kNone;
  }
  if (goal_ != Goal::kNone) return;

  if (grasp_request_) {
    {
      // A reset since this step began: the next step forgets the request.
      std::lock_guard<std::mutex> lock(mutex_);
      if (reset_requested_) return;
    }
    if (grasp_.isServerConnected()) {
      sendGrasp(*grasp_request_, options);
      grasp_width_ = grasp_request_;
    } else {
      setFault("contact detected but " + nh_.resolveName("grasp") + " is not connected");
    }
    grasp_request_.reset();
    return;
  }

  std::optional<double> target;
  std::uint64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation = generation_;
    target = pending_;
    pending_.reset();
  }
  if (!target) return;
  // Held or reset after the target was taken: dropped (one that comes between this check and
  // the send below still goes out; the hand runs one goal at a time and the next waits).
  if (cancelledSince(generation)) return;

  if (rigid && grasp_width_) {
    // Holding a rigid object: closing further would only push into it.
    if (*target <= *grasp_width_ + options.epsilon_outer) return;
    grasp_width_.reset();
    std::lock_guard<std::mutex> lock(mutex_);
    status_.grasped = false;
    status_.contact = false;
  }
  if (have_sent_ && std::abs(*target - goal_width_) <= options.command_dead_band) return;
  sendMove(*target, options);
  contact_grasps_ = true;
}

void FrankaHandClient::checkRunningGoal(const FrankaHandOptions& options, bool rigid) {
  const double age = (ros::Time::now() - goal_sent_).toSec();
  if (goal_ == Goal::kStop) {
    // A stop before the contact grasp. Its outcome does not matter (it is unreliable on the
    // real hand); waiting for it keeps the grasp from reaching the hand first and being
    // superseded by the stop.
    if (stop_.getState().isDone() || age > kStopWait) goal_ = Goal::kNone;
    return;
  }
  const char* name = goal_ == Goal::kMove ? "move" : "grasp";
  const actionlib::SimpleClientGoalState state =
      goal_ == Goal::kMove ? move_.getState() : grasp_.getState();
  const bool contact_grasp =
      rigid && options.rigid_contact_grasp && goal_ == Goal::kMove && contact_grasps_;
  const std::optional<double> measured = measuredWidth();
  const bool above_target = measured && *measured > goal_width_ + options.contact_tolerance;

  if (state.isDone()) {
    bool success = false;
    std::string error;
    if (state == actionlib::SimpleClientGoalState::SUCCEEDED) {
      if (goal_ == Goal::kMove) {
        const auto result = move_.getResult();
        success = result && result->success;
        error = result ? result->error : "no result";
      } else {
        const auto result = grasp_.getResult();
        success = result && result->success;
        error = result ? result->error : "no result";
      }
    } else {
      error = describe(state);
    }
    // A grasp dropped before it ran (superseded in the hand's queue) is sent again.
    const bool superseded = state == actionlib::SimpleClientGoalState::PREEMPTED ||
                            state == actionlib::SimpleClientGoalState::RECALLED;
    std::lock_guard<std::mutex> lock(mutex_);
    if (success) {
      status_.fault.clear();
      if (goal_ == Goal::kGrasp) status_.grasped = true;
    } else {
      ++status_.failures;
      status_.fault = std::string(name) + " goal failed: " + error;
      if (goal_ == Goal::kGrasp) {
        if (superseded && grasp_width_ && grasp_retries_ < kMaxGraspRetries) {
          ++grasp_retries_;
          grasp_request_ = grasp_width_;
        }
        grasp_width_.reset();
      }
      if (contact_grasp && above_target) {
        status_.contact = true;
        grasp_request_ = *measured;
      }
    }
    goal_ = Goal::kNone;
    return;
  }

  if (age > options.goal_timeout) {
    if (goal_ == Goal::kMove) move_.cancelGoal();
    if (goal_ == Goal::kGrasp) grasp_.cancelGoal();
    std::ostringstream fault;
    fault << name << " goal timed out after " << options.goal_timeout << " s";
    std::lock_guard<std::mutex> lock(mutex_);
    ++status_.timeouts;
    status_.fault = fault.str();
    if (contact_grasp && above_target) {
      status_.contact = true;
      grasp_request_ = *measured;
    }
    goal_ = Goal::kNone;
    return;
  }

  const std::optional<double> contact_width =
      contact_grasp ? stalledAbove(options, goal_width_) : std::nullopt;
  if (contact_width) {
    // The fingers stopped short of the target on a rigid object: stop, then grasp it.
    move_.cancelGoal();
    goal_ = Goal::kNone;
    if (stop_.isServerConnected()) {
      stop_.sendGoal(visgrasp_msgs::StopGoal());
      goal_ = Goal::kStop;
      goal_sent_ = ros::Time::now();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    status_.contact = true;
    grasp_request_ = *contact_width;
  }
}

std::optional<double> FrankaHandClient::stalledAbove(const FrankaHandOptions& options,
                                                     double target) {
  std::lock_guard<std::mutex> lock(mutex_);
  return stalledContactWidth(samples_, target, goal_sent_.toSec(), ros::Time::now().toSec(),
                             options);
}

void FrankaHandClient::sendMove(double width, const FrankaHandOptions& options) {
  const std::optional<double> safe = safeHandWidth(width, options);
  if (!safe) {
    setFault("refused a move to a non-finite width");
    return;
  }
  visgrasp_msgs::MoveGoal goal;
  goal.width = *safe;
  goal.speed = options.move_speed;
  move_.sendGoal(goal);
  goal_ = Goal::kMove;
  goal_sent_ = ros::Time::now();
  goal_width_ = goal.width;
  have_sent_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.goals_sent;
  status_.last_goal_width = goal.width;
  status_.busy = true;
}

void FrankaHandClient::sendGrasp(double width, const FrankaHandOptions& options) {
  const std::optional<double> safe = safeHandWidth(width, options);
  if (!safe) {
    setFault("refused a grasp at a non-finite width");
    return;
  }
  visgrasp_msgs::GraspGoal goal;
  goal.width = *safe;
  goal.epsilon.inner = options.epsilon_inner;
  goal.epsilon.outer = options.epsilon_outer;
  goal.speed = options.grasp_speed;
  goal.force = options.grasp_force;
  grasp_.sendGoal(goal);
  goal_ = Goal::kGrasp;
  goal_sent_ = ros::Time::now();
  goal_width_ = goal.width;
  have_sent_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.goals_sent;
  status_.last_goal_width = goal.width;
  status_.busy = true;
}

}  // namespace visgrasp_control
