<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rlv_example_controller</name>
  <version>0.1.0</version>
  <description>An external attitude controller for the RLV SIL bench, written from its interface control document alone (docs/interface.md): a PD law on the attitude error. It imports nothing of the bench.</description>
  <maintainer email="gnc-sil@example.com">RLV SIL team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
