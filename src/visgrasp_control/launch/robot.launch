<launch>
  <!-- Real robot: Franka arm under a Cartesian impedance controller (equilibrium pose topic),
       the real franka_gripper actions, a USB wrist camera and the neural perception backends.
       Perception can run on a separate GPU machine (gpu_host:=...) while the controller, the
       task and the gripper client stay on the robot PC.

       Examples:
         roslaunch visgrasp_control robot.launch
         roslaunch visgrasp_control robot.launch gpu_host:=gpu-box gpu_user:=robot \
             gpu_env_loader:=/home/robot/visgrasp/devel/env.sh
       then: rostopic pub -1 /pick_and_place/goal ... or the actionlib client of your choice. -->
  <!-- numpy's OpenBLAS threads busy-wait (sched_yield) between calls and took a whole core. -->
  <env name="OPENBLAS_NUM_THREADS" value="$(optenv OPENBLAS_NUM_THREADS 1)"/>

  <!-- Camera: a USB camera driver publishing these topics (started here with start_usb_cam). -->
  <arg name="camera_image" default="/usb_cam/image_raw"/>
  <arg name="camera_info" default="/usb_cam/camera_info"/>
  <arg name="start_usb_cam" default="false" doc="start usb_cam (not in Debian; ROS Noetic pkg)"/>
  <arg name="video_device" default="/dev/video0"/>
  <arg name="camera_info_url" default="" doc="usb_cam's intrinsics, e.g. file:///home/robot/.ros/camera_info/wrist.yaml (camera_calibration); without them its K is zero and object centring fails"/>
  <!-- Hand-eye calibration: camera_optical_frame in hand_frame, "x y z qx qy qz qw" (m). Empty:
       publish that transform yourself; without it object centring fails ("no camera model"). -->
  <arg name="camera_in_hand" default=""/>

  <!-- Arm and hand (franka_ros): equilibrium pose of franka_example_controllers'
       cartesian_impedance_example_controller, and the franka_gripper node's actions. -->
  <arg name="equilibrium_pose" default="/cartesian_impedance_example_controller/equilibrium_pose"/>
  <arg name="gripper_ns" default="/franka_gripper"/>
  <arg name="start_franka" default="false" doc="also start franka_ros (needs robot_ip)"/>
  <arg name="robot_ip" default="172.16.0.2"/>
  <arg name="arm_id" default="panda"/>
  <arg name="franka_ros_takes_arm_id" default="true"
       doc="franka_ros 0.9 or newer; false for older ones, whose franka_control.launch has no arm_id (their arm is panda)"/>
  <arg name="home_gripper" default="true"
       doc="home the Franka Hand (franka_gripper homing) before the task's first goal"/>
  <arg name="hand_frame" default="$(arg arm_id)_hand"/>
  <!-- The impedance controller moves O_T_EE: Desk's end effector, 0.1034 m past panda_hand for
       the Franka Hand (franka_description's panda_hand_tcp). Set it to your Desk setting. -->
  <arg name="ee_offset" default="0.1034"/>
  <arg name="world_frame" default="panda_link0"/>
  <!-- Perception (paper models; weights under $MODELS, see perception.yaml). -->
  <arg name="perception_config" default="$(find visgrasp_perception)/config/perception.yaml"/>
  <arg name="gpu_host" default="" doc="run perception there (roslaunch machine tag); empty: here"/>
  <arg name="gpu_user" default="$(optenv USER robot)"/>
  <arg name="gpu_env_loader" default="$(optenv VISGRASP_ROOT /opt/visgrasp)/devel/env.sh"/>
  <arg name="calibration_file" default="$(env HOME)/.ros/visgrasp/calibration.json"/>
  <arg name="rviz" default="$(eval optenv('DISPLAY', '') != '')"/>

  <param name="use_sim_time" value="false"/>

  <machine if="$(eval arg('gpu_host') != '')" name="gpu" address="$(arg gpu_host)"
           user="$(arg gpu_user)" env-loader="$(arg gpu_env_loader)" timeout="20"/>

  <!-- franka_control and the impedance controller only: franka_example_controllers' own
       launch file also starts an interactive marker that streams its pose on the same
       equilibrium_pose topic, which would fight the task's. -->
  <group if="$(arg start_franka)">
    <include if="$(arg franka_ros_takes_arm_id)"
             file="$(find franka_control)/launch/franka_control.launch">
      <arg name="robot_ip" value="$(arg robot_ip)"/>
      <arg name="arm_id" value="$(arg arm_id)"/>
      <arg name="load_gripper" value="true"/>
    </include>
    <include unless="$(arg franka_ros_takes_arm_id)"
             file="$(find franka_control)/launch/franka_control.launch">
      <arg name="robot_ip" value="$(arg robot_ip)"/>
      <arg name="load_gripper" value="true"/>
    </include>
    <rosparam command="load" subst_value="true"
              file="$(find franka_example_controllers)/config/franka_example_controllers.yaml"/>
    <node name="controller_spawner" pkg="controller_manager" type="spawner" respawn="false"
          output="screen" args="cartesian_impedance_example_controller"/>
  </group>

  <node if="$(arg start_usb_cam)" pkg="usb_cam" type="usb_cam_node" name="usb_cam">
    <param name="video_device" value="$(arg video_device)"/>
    <param name="image_width" value="640"/>
    <param name="image_height" value="480"/>
    <param name="framerate" value="30"/>
    <param name="pixel_format" value="yuyv"/>
    <param name="camera_frame_id" value="camera_optical_frame"/>
    <param name="camera_info_url" value="$(arg camera_info_url)"/>
  </node>
  <node unless="$(eval arg('camera_in_hand') == '')" pkg="tf2_ros" type="static_transform_publisher"
        name="camera_in_hand" args="$(arg camera_in_hand) $(arg hand_frame) camera_optical_frame"/>

  <!-- Perception on the robot PC ... -->
  <node if="$(eval arg('gpu_host') == '')" pkg="visgrasp_perception" type="pipeline_node"
        name="perception_pipeline" output="screen">
    <rosparam command="load" file="$(arg perception_config)"/>
    <param name="image_topic" value="$(arg camera_image)"/>
    <param name="camera_info_topic" value="$(arg camera_info)"/>
  </node>
  <!-- ... or on the GPU machine: the same node, started there over ssh by roslaunch. -->
  <node if="$(eval arg('gpu_host') != '')" machine="gpu" pkg="visgrasp_perception"
        type="pipeline_node" name="perception_pipeline" output="screen">
    <rosparam command="load" file="$(arg perception_config)"/>
    <param name="image_topic" value="$(arg camera_image)"/>
    <param name="camera_info_topic" value="$(arg camera_info)"/>
    <param name="device" value="cuda"/>
  </node>

  <node pkg="visgrasp_perception" type="stiffnet_node" name="stiffnet" output="screen">
    <rosparam command="load" file="$(find visgrasp_perception)/config/stiffnet.yaml"/>
  </node>

  <!-- Controller nodelet on the robot PC, next to the gripper. -->
  <node pkg="nodelet" type="nodelet" name="visgrasp_manager" args="manager" output="screen"/>
  <include file="$(find visgrasp_control)/launch/grasp_controller.launch">
    <arg name="manager" value="visgrasp_manager"/>
  </include>
  <param name="grasp_controller/gripper_ns" value="$(arg gripper_ns)"/>

  <node pkg="visgrasp_control" type="pick_and_place_server" name="pick_and_place_server"
        output="screen">
    <rosparam command="load" file="$(find visgrasp_control)/config/task.yaml"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="hand_frame" value="$(arg hand_frame)"/>
    <param name="arm_ee_offset" value="$(arg ee_offset)"/>
    <param name="tcp_frame" value="$(arg arm_id)_hand_tcp"/>
    <param name="names/equilibrium_pose" value="$(arg equilibrium_pose)"/>
    <param name="names/camera_info" value="$(arg camera_info)"/>
    <param name="names/gripper_ns" value="$(arg gripper_ns)"/>
    <param name="prior_path" value="$(find visgrasp_control)/config/dmin_prior.json"/>
    <param name="calibration/store_path" value="$(arg calibration_file)"/>
    <!-- The real hand needs ~1 s per command: generous gripper timeout. -->
    <param name="timeouts/gripper" value="10.0"/>
    <param name="gripper/home_before_first_goal" value="$(arg home_gripper)"/>
  </node>

  <node if="$(arg rviz)" pkg="visgrasp_control" type="tracked_points_markers"
        name="tracked_points_markers"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find visgrasp_control)/rviz/visgrasp.rviz"/>
</launch>
