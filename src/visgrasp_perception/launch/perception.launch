<launch>
  <!-- Perception pipeline. config: perception.yaml (paper models) or perception_offline.yaml. -->
  <!-- numpy's OpenBLAS threads busy-wait (sched_yield) between calls and took a whole core. -->
  <env name="OPENBLAS_NUM_THREADS" value="$(optenv OPENBLAS_NUM_THREADS 1)"/>
  <arg name="config" default="$(find visgrasp_perception)/config/perception.yaml"/>
  <arg name="k" default="4"/>
  <arg name="output" default="screen"/>
  <node pkg="visgrasp_perception" type="pipeline_node" name="perception_pipeline"
        output="$(arg output)" required="false">
    <rosparam command="load" file="$(arg config)"/>
    <param name="assignment/k" value="$(arg k)"/>
  </node>
</launch>
