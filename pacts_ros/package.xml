<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pacts_ros</name>
  <version>0.1.0</version>
  <description>ROS 2 nodes (skill, planner, component container), launch files and the pacts-ros CLI (ros2 verbs where ros2cli is absent).</description>
  <maintainer email="pacts@example.com">PACTS team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>pacts_interfaces</exec_depend>
  <exec_depend>pacts_core</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>sim_bridge</exec_depend>  <!-- the simulators sim_bridge_node runs -->
  <exec_depend>ros2_verbs</exec_depend>  <!-- pacts-demo and compose-eval launch and record with it -->
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
