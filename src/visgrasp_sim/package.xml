<?xml version="1.0"?>
<package format="3">
  <name>visgrasp_sim</name>
  <version>0.1.0</version>
  <description>Headless Bullet (pybullet) simulator of a Franka arm and Hand with a wrist camera, rigid and soft objects, and the franka_gripper action interface.</description>
  <maintainer email="visgrasp@example.org">visgrasp developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>
  <depend>rospy</depend>
  <depend>visgrasp_msgs</depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- pybullet (with pybullet_data and pybullet_utils) comes from the pinned venv
       (tools/requirements.txt), not from rosdep; the venv's numpy pin shadows python3-numpy. -->
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
