<?xml version="1.0"?>
<package format="3">
  <name>visgrasp_control</name>
  <version>0.1.0</version>
  <description>Procrustes shape signals, deformable and rigid width laws, the grasp controller nodelet and a non-blocking Franka Hand client.</description>
  <maintainer email="visgrasp@example.org">visgrasp developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_srvs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>diagnostic_updater</depend>
  <depend>diagnostic_msgs</depend>
  <depend>visgrasp_msgs</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <build_depend>nlohmann-json3-dev</build_depend>
  <!-- The pick-and-place task (python/visgrasp_task, scripts/). -->
  <exec_depend>rospy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- matplotlib and Pillow (plots, GIF) come from the pinned venv (tools/requirements.txt): a
       Debian python3-matplotlib beside the venv's breaks mpl_toolkits. -->
  <!-- robot.launch starts the perception pipeline and StiffNET. -->
  <exec_depend>visgrasp_perception</exec_depend>
  <!-- The simulated franka_gripper, for test/grasp_controller_sim_gripper.test only: a robot
       installation does not need the simulator. -->
  <test_depend>visgrasp_sim</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
