<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rlv_analysis</name>
  <version>0.1.0</version>
  <description>Offline analysis of recorded RLV SIL runs: decoding the MCAP (read by rlv_recording), metrics, reports, comparisons and the paper reproduction.</description>
  <maintainer email="gnc-sil@example.com">RLV SIL team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rlv_common</exec_depend>
  <exec_depend>rlv_recording</exec_depend>
  <exec_depend>rlv_controller</exec_depend>
  <exec_depend>rlv_plant</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- python-control (PyPI "control", pinned in requirements.txt): the margins -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
