<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pmf_node</name>
  <version>0.1.0</version>
  <description>PMF relational positioning node: solves where a mobile object can be given geometric relations to fixed ones, and guides a teleoperated robot inside the solution subspace (targets, guidance wrenches).</description>
  <maintainer email="pmf@example.invalid">pmf developers</maintainer>
  <license>Apache-2.0</license>
  <!-- Built with colcon-ros-cargo / cargo-ament-build: the pmf_node binary
       into lib/pmf_node, launch/ and config/ into share/pmf_node
       (Cargo.toml [package.metadata.ros]). -->
  <depend>pmf_msgs</depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
