<launch>
  <!-- Headless simulated pick-and-place: Bullet sim + offline perception + grasp controller
       nodelet + StiffNET + pick_and_place_server; with driver:=true the demo driver runs the
       listed objects, writes out_dir/summary.json, plots and GIFs, and ends the launch. -->
  <!-- numpy's OpenBLAS threads busy-wait (sched_yield) between calls and took a whole core. -->
  <env name="OPENBLAS_NUM_THREADS" value="$(optenv OPENBLAS_NUM_THREADS 1)"/>
  <arg name="objects" default="bottle,lettuce"/>
  <arg name="out_dir" default="$(optenv VISGRASP_ROOT .)/results/demo"/>
  <arg name="driver" default="true" doc="run the demo driver (false: only the stack, e.g. for rostests)"/>
  <arg name="gripper_timing" default="franka" doc="ideal | franka"/>
  <arg name="detector" default="sim_gt"/>
  <arg name="segmenter" default="grabcut"/>
  <arg name="tracker" default="lk"/>
  <arg name="k" default="4" doc="tracked points per object (the paper: 4)"/>
  <!-- Controller overrides; empty: the value in visgrasp_control's config/grasp_controller.yaml -->
  <arg name="d_filter_tau" default="" doc="controller low-pass on D [s] (0: off)"/>
  <arg name="sf_filter_tau" default="" doc="controller low-pass on s_f [s] (0: off, the paper's law)"/>
  <arg name="max_width_rate" default="" doc="controller width rate limit [m/s] (0: off)"/>
  <arg name="record_bag" default="" doc="bag path to record the run into (empty: none)"/>
  <arg name="calibration_file" default="$(arg out_dir)/calibration.json"/>
  <arg name="rviz" default="$(eval optenv('DISPLAY', '') != '')"/>
  <!-- Perception faults (benchmark): any non-zero value inserts the fault relay. -->
  <arg name="drop_probability" default="0.0"/>
  <arg name="noise_px" default="0.0"/>
  <arg name="latency" default="0.0"/>
  <arg name="faults" default="$(eval float(arg('drop_probability')) + float(arg('noise_px')) + float(arg('latency')) > 0)"/>
  <arg name="output" default="log"/>

  <param name="use_sim_time" value="true"/>

  <node pkg="visgrasp_sim" type="sim_node" name="sim_node" output="$(arg output)" required="true">
    <rosparam command="load" file="$(find visgrasp_sim)/config/sim.yaml"/>
    <param name="gripper/timing_model" value="$(arg gripper_timing)"/>
  </node>

  <include file="$(find visgrasp_perception)/launch/perception.launch">
    <arg name="config" value="$(find visgrasp_perception)/config/perception_offline.yaml"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="k" value="$(arg k)"/>
  </include>
  <param name="perception_pipeline/detector/backend" value="$(arg detector)"/>
  <param name="perception_pipeline/segmenter/backend" value="$(arg segmenter)"/>
  <param name="perception_pipeline/tracker/backend" value="$(arg tracker)"/>

  <node pkg="visgrasp_perception" type="stiffnet_node" name="stiffnet" output="$(arg output)">
    <rosparam command="load" file="$(find visgrasp_perception)/config/stiffnet.yaml"/>
  </node>

  <node if="$(arg faults)" pkg="visgrasp_control" type="tracked_points_faults"
        name="tracked_points_faults" output="$(arg output)">
    <param name="drop_probability" value="$(arg drop_probability)"/>
    <param name="noise_px" value="$(arg noise_px)"/>
    <param name="latency" value="$(arg latency)"/>
  </node>

  <node pkg="nodelet" type="nodelet" name="visgrasp_manager" args="manager"
        output="$(arg output)"/>
  <include file="$(find visgrasp_control)/launch/grasp_controller.launch">
    <arg name="manager" value="visgrasp_manager"/>
    <arg name="tracked_points" value="$(eval '/perception/tracked_points_faulty' if str(arg('faults')).lower() in ('true', '1') else '/perception/tracked_points')"/>
  </include>
  <param if="$(eval arg('d_filter_tau') != '')" name="grasp_controller/d_filter_tau"
         type="double" value="$(arg d_filter_tau)"/>
  <param if="$(eval arg('sf_filter_tau') != '')" name="grasp_controller/sf_filter_tau"
         type="double" value="$(arg sf_filter_tau)"/>
  <param if="$(eval arg('max_width_rate') != '')" name="grasp_controller/max_width_rate"
         type="double" value="$(arg max_width_rate)"/>

  <node pkg="visgrasp_control" type="pick_and_place_server" name="pick_and_place_server"
        output="$(arg output)">
    <rosparam command="load" file="$(find visgrasp_control)/config/task.yaml"/>
    <param name="prior_path" value="$(find visgrasp_control)/config/dmin_prior.json"/>
    <param name="calibration/store_path" value="$(arg calibration_file)"/>
  </node>

  <node if="$(eval arg('record_bag') != '')" pkg="rosbag" type="record" name="recorder"
        args="-O $(arg record_bag) /pick_and_place/goal /pick_and_place/feedback /pick_and_place/result /grasp_controller/state /sim/object_state /franka_gripper/move/goal /franka_gripper/grasp/goal /perception/tracked_points /equilibrium_pose"/>

  <node if="$(arg driver)" pkg="visgrasp_control" type="pick_place_demo" name="pick_place_demo"
        output="screen" required="true">
    <param name="objects" value="$(arg objects)"/>
    <param name="out_dir" value="$(arg out_dir)"/>
  </node>

  <node if="$(arg rviz)" pkg="visgrasp_control" type="tracked_points_markers"
        name="tracked_points_markers"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find visgrasp_control)/rviz/visgrasp.rviz"/>
</launch>
