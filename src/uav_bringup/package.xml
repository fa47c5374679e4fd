<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the multi-UAV stack: the launch plan (one place that says which nodes run with which parameters), launch/sim.launch.py built from it, config/stack.params.yaml and an RViz configuration.</description>
  <maintainer email="team@example.com">UAV Nav Team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>uav_msgs_py</exec_depend>
  <exec_depend>uav_sim_world</exec_depend>
  <exec_depend>uav_cellular_model</exec_depend>
  <exec_depend>uav_nav_policy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
