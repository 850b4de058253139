<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_bridge</name>
  <version>0.1.0</version>
  <description>Simulators (gymnasium envs), scripted experts, predicate oracles and demonstration recorders: no ROS (the bridge node that puts them on the graph is pacts_ros sim_bridge_node).</description>
  <maintainer email="pacts@example.com">PACTS team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>pacts_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
