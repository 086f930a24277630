<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fcctl_msgs</name>
  <version>0.1.0</version>
  <description>
    Messages of fcctl's stage logs (explicit force control with a compliant sensor): the
    controller state, the robot interface, the tracked object and the impedance adaptation.
    The definitions are those fcctl ships in fcctl/logs/msg/ and stores in every MCAP log;
    building this package lets ros2 bag play publish them and other nodes subscribe.
  </description>
  <maintainer email="fcctl@example.org">fcctl maintainers</maintainer>
  <license>MIT</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <build_depend>rosidl_default_generators</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
