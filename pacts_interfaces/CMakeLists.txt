cmake_minimum_required(VERSION 3.8)
project(pacts_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# The same files are parsed at run time by pacts_ros/dds where ROS 2 is not installed.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Observation.msg"
  "msg/ActionChunk.msg"
  "msg/PredicateState.msg"
  "msg/PredicateBeliefs.msg"
  "msg/PlanStatus.msg"
  "srv/SetGoal.srv"
  "srv/Perturb.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
