cmake_minimum_required(VERSION 3.8)
project(pacts_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)

# The ROS 2 wheels of the package index export the Python include folders of the machine that
# built them (/opt/python/...); point those at this Python's. A no-op on apt or source installs.
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    continue()
  endif()
  set(_kept "")
  set(_relocated FALSE)
  foreach(_dir IN LISTS _dirs)
    if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
      list(APPEND _kept "${_dir}")
    else()
      set(_relocated TRUE)
    endif()
  endforeach()
  if(_relocated)
    list(APPEND _kept ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    list(REMOVE_DUPLICATES _kept)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Observation.msg"
  "msg/ActionChunk.msg"
  "msg/PredicateState.msg"
  "msg/PredicateBeliefs.msg"
  "msg/PlanStatus.msg"
  "msg/Lease.msg"
  "msg/ManagedNodes.msg"
  "srv/SetGoal.srv"
  "srv/Perturb.srv"
  "action/ExecuteGoal.action"
  DEPENDENCIES builtin_interfaces std_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
