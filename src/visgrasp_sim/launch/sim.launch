<launch>
  <!-- Bullet sim node alone (sim time). demo.launch (task engineer) starts the full stack. -->
  <!-- numpy's OpenBLAS threads busy-wait (sched_yield) between calls and took a whole core. -->
  <env name="OPENBLAS_NUM_THREADS" value="$(optenv OPENBLAS_NUM_THREADS 1)"/>
  <arg name="object" default="bottle"/>
  <arg name="gripper_timing" default="ideal" doc="ideal | franka"/>
  <arg name="real_time_factor" default="0.0" doc="0 = as fast as possible"/>
  <arg name="output" default="log"/>
  <param name="use_sim_time" value="true"/>
  <node pkg="visgrasp_sim" type="sim_node" name="sim_node" output="$(arg output)" required="true">
    <rosparam command="load" file="$(find visgrasp_sim)/config/sim.yaml"/>
    <param name="gripper/timing_model" value="$(arg gripper_timing)"/>
    <param name="node/object" value="$(arg object)"/>
    <param name="node/real_time_factor" value="$(arg real_time_factor)"/>
  </node>
</launch>
