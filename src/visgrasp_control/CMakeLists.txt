cmake_minimum_required(VERSION 3.10)
project(visgrasp_control)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

set(ROS_DEPS roscpp nodelet pluginlib actionlib actionlib_msgs sensor_msgs std_srvs
    diagnostic_updater diagnostic_msgs dynamic_reconfigure visgrasp_msgs)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS})
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The task engineer's Python package visgrasp_task (python/) and scripts (scripts/).
catkin_python_setup()

generate_dynamic_reconfigure_options(cfg/GraspController.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES visgrasp_control_core visgrasp_control_hand
  CATKIN_DEPENDS ${ROS_DEPS}
  DEPENDS EIGEN3)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})

# ROS-free core: Procrustes, width laws, D_min calibration, replay (one source of truth for the
# nodelet, the replay tool and the benchmarks), the Franka Hand client's rules.
add_library(visgrasp_control_core
  src/procrustes.cpp src/width_controller.cpp src/replay.cpp src/franka_hand_rules.cpp)
target_link_libraries(visgrasp_control_core yaml-cpp nlohmann_json::nlohmann_json)
# GCC 12 false positive inside Eigen's fixed-size JacobiSVD.
set_source_files_properties(src/procrustes.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# Non-blocking Franka Hand client (roscpp + actionlib).
add_library(visgrasp_control_hand src/franka_hand_client.cpp)
add_dependencies(visgrasp_control_hand ${catkin_EXPORTED_TARGETS})
target_link_libraries(visgrasp_control_hand visgrasp_control_core ${catkin_LIBRARIES})

add_library(visgrasp_control_nodelets src/nodelets/grasp_controller_nodelet.cpp)
add_dependencies(visgrasp_control_nodelets ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})
target_link_libraries(visgrasp_control_nodelets
  visgrasp_control_core visgrasp_control_hand ${catkin_LIBRARIES})

add_executable(grasp_controller_node src/nodes/grasp_controller_node.cpp)
target_link_libraries(grasp_controller_node ${catkin_LIBRARIES})

add_executable(visgrasp_replay src/tools/visgrasp_replay.cpp)
target_link_libraries(visgrasp_replay visgrasp_control_core)

# Benchmarks (run by bench/run.sh, not by the tests).
add_executable(bench_core bench/bench_core.cpp)
target_link_libraries(bench_core visgrasp_control_core)
add_executable(bench_latency bench/bench_latency.cpp)
add_dependencies(bench_latency ${catkin_EXPORTED_TARGETS})
target_link_libraries(bench_latency ${catkin_LIBRARIES})

# Installed by glob (catkin_lint cannot expand it, hence the quotes and the pragma); bench/run.sh
# is a development tool run from the source tree.
#catkin_lint: ignore uninstalled_script
file(GLOB node_scripts RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS scripts/*)
catkin_install_python(PROGRAMS "${node_scripts}" DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS visgrasp_control_core visgrasp_control_hand visgrasp_control_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS grasp_controller_node visgrasp_replay bench_core bench_latency
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  catkin_add_gtest(test_procrustes test/test_procrustes.cpp)
  target_link_libraries(test_procrustes visgrasp_control_core gtest_main)
  catkin_add_gtest(test_width_controller test/test_width_controller.cpp)
  target_link_libraries(test_width_controller visgrasp_control_core gtest_main)
  catkin_add_gtest(test_franka_hand_rules test/test_franka_hand_rules.cpp)
  target_link_libraries(test_franka_hand_rules visgrasp_control_core gtest_main)
  file(GLOB rostests CONFIGURE_DEPENDS test/*.test)
  foreach(t ${rostests})
    add_rostest(${t})
  endforeach()
endif()
