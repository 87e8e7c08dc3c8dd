<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rlv_experiments</name>
  <version>0.1.0</version>
  <description>Experiment drivers of the RLV bench: Monte Carlo campaigns on Dask, soak, consecutive runs, the bench, the law study and the paper reproduction.</description>
  <maintainer email="gnc-sil@example.com">RLV SIL team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rlv_common</exec_depend>
  <exec_depend>rlv_plant</exec_depend>
  <exec_depend>rlv_guidance</exec_depend>
  <exec_depend>rlv_controller</exec_depend>
  <exec_depend>rlv_recording</exec_depend>
  <exec_depend>rlv_sil</exec_depend>
  <exec_depend>rlv_analysis</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
