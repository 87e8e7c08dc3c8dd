<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rlv_sil</name>
  <version>0.1.0</version>
  <description>Run orchestration of the RLV bench: scenarios, the run resolved once, the runner behind scripts/sil.sh and the composed (one-process) graph.</description>
  <maintainer email="gnc-sil@example.com">RLV SIL team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rlv_common</exec_depend>
  <exec_depend>rlv_plant</exec_depend>
  <exec_depend>rlv_guidance</exec_depend>
  <exec_depend>rlv_controller</exec_depend>
  <exec_depend>rlv_recording</exec_depend>
  <exec_depend>rlv_analysis</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
