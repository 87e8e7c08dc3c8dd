<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rlv_recording</name>
  <version>0.1.0</version>
  <description>The RLV bench recording: the recorder (a lockstep peer writing rosbag2 MCAP bags), replay, and the bag itself without rclpy: its layout in a run directory, writer, reader, format and message definitions.</description>
  <maintainer email="gnc-sil@example.com">RLV SIL team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rlv_common</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
