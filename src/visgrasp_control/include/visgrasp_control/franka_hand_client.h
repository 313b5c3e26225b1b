// Non-blocking, latest-wins client of the franka_gripper action servers.
#pragma once

#include <actionlib/client/simple_action_client.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <visgrasp_msgs/GraspAction.h>
#include <visgrasp_msgs/MoveAction.h>
#include <visgrasp_msgs/StopAction.h>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "visgrasp_control/franka_hand_rules.h"

namespace visgrasp_control {

struct HandStatus {
  bool server_connected = false;
  bool busy = false;  // a goal is running
  bool has_measurement = false;
  double measured_width = 0.0;   // sum of the two finger positions [m]
  double last_goal_width = 0.0;  // width of the last goal sent [m]
  bool contact = false;          // rigid: measured width stopped following the command
  bool grasped = false;          // a grasp goal succeeded
  std::uint32_t goals_sent = 0;
  std::uint32_t timeouts = 0;
  std::uint32_t failures = 0;  // aborted / rejected / unsuccessful goals
  std::string fault;           // last problem, empty when none
};

class FrankaHandClient {
 public:
  // `nh` is the namespace of the franka_gripper node (its move/grasp/stop servers and
  // joint_states topic); its callback queue must be serviced (e.g. a nodelet's MT queue).
  FrankaHandClient(const ros::NodeHandle& nh, const FrankaHandOptions& options);
  ~FrankaHandClient();
  FrankaHandClient(const FrankaHandClient&) = delete;
  FrankaHandClient& operator=(const FrankaHandClient&) = delete;

  // Refuses options handOptionsError() finds wrong (keeps the ones in use; returns false).
  bool setOptions(const FrankaHandOptions& options);
  void setRigid(bool rigid);

  // Never blocks on the hand: keeps the latest target, sent when the running goal ends.
  // Non-finite targets are refused (returns false); others are clamped to [w_min, w_max].
  bool command(double width);
  // Drops a pending target: the hand finishes its running goal and gets no new one.
  void hold();
  // Forgets contact / grasp state (a new grasp starts).
  void resetGrasp();

  HandStatus status() const;
  // The latest finger width, or nothing when joint_states are missing or older than
  // kMeasurementMaxAge.
  std::optional<double> measuredWidth() const;

 private:
  enum class Goal { kNone, kMove, kGrasp, kStop };
  void jointStatesCallback(const sensor_msgs::JointStateConstPtr& msg);
  void workerLoop();
  void step();
  void checkRunningGoal(const FrankaHandOptions& options, bool rigid);
  // stalledContactWidth() over the samples of the running move.
  std::optional<double> stalledAbove(const FrankaHandOptions& options, double target);
  void sendMove(double width, const FrankaHandOptions& options);
  void sendGrasp(double width, const FrankaHandOptions& options);
  void setFault(const std::string& fault);
  // True when hold() or resetGrasp() came after `generation` was read: nothing may be sent.
  bool cancelledSince(std::uint64_t generation) const;
  // The newest joint_states sample is at most kMeasurementMaxAge old (mutex_ held).
  bool measurementFresh() const;

  ros::NodeHandle nh_;
  actionlib::SimpleActionClient<visgrasp_msgs::MoveAction> move_;
  actionlib::SimpleActionClient<visgrasp_msgs::GraspAction> grasp_;
  actionlib::SimpleActionClient<visgrasp_msgs::StopAction> stop_;
  ros::Subscriber joint_states_sub_;

  // Shared with the frame loop and the joint_states callback.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  FrankaHandOptions options_;
  bool rigid_ = false;
  std::optional<double> pending_;
  bool reset_requested_ = false;
  std::uint64_t generation_ = 0;  // counts hold() and resetGrasp() calls
  std::deque<WidthSample> samples_;
  HandStatus status_;
  bool running_ = true;

  // Worker-thread only.
  Goal goal_ = Goal::kNone;
  ros::Time goal_sent_;
  double goal_width_ = 0.0;
  bool have_sent_ = false;
  std::optional<double> grasp_request_;
  std::optional<double> grasp_width_;  // held object's width after contact
  int grasp_retries_ = 0;
  bool contact_grasps_ = false;  // a contact may become a grasp: a move sent since the reset

  std::thread worker_;
};

}  // namespace visgrasp_control
