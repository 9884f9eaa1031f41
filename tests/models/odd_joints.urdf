<?xml version="1.0"?>
<!-- A test chain for the Newton–Euler sweeps against KDL (tests/robot_kdl_test.cpp): a
     revolute joint about a tilted axis, a prismatic joint, a continuous joint about a
     general axis, rpy origins everywhere, inertials turned by their own rpy, and a link
     fixed to a moving one (lumped into its body). -->
<robot name="odd_joints">
  <link name="base_link"/>
  <joint name="tilt" type="revolute">
    <parent link="base_link"/>
    <child link="arm"/>
    <origin xyz="0.05 -0.02 0.1" rpy="0.3 0.1 -0.2"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.02 0.1 0.03" rpy="0.4 0.2 0.1"/>
      <mass value="1.7"/>
      <inertia ixx="0.021" ixy="0.002" ixz="-0.001" iyy="0.018" iyz="0.003" izz="0.012"/>
    </inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="arm"/>
    <child link="carriage"/>
    <origin xyz="0 0.2 0.05" rpy="-0.2 0.5 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.01 -0.02 0.04" rpy="0 0 0.3"/>
      <mass value="0.9"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="0" iyy="0.006" iyz="-0.0004" izz="0.005"/>
    </inertial>
  </link>
  <joint name="bracket_mount" type="fixed">
    <parent link="carriage"/>
    <child link="bracket"/>
    <origin xyz="0.03 0.01 0.08" rpy="0.7 -0.3 0.2"/>
  </joint>
  <link name="bracket">
    <inertial>
      <origin xyz="0 0.02 0.01" rpy="0.1 0.2 0.3"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0.0002" iyy="0.0015" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
  <joint name="twist" type="continuous">
    <parent link="bracket"/>
    <child link="hand"/>
    <origin xyz="0.1 0 0.02" rpy="0.2 0.2 -0.4"/>
    <axis xyz="0.48 0.6 0.64"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.05 0.01 -0.02" rpy="-0.3 0.1 0.6"/>
      <mass value="0.6"/>
      <inertia ixx="0.002" ixy="-0.0003" ixz="0.0001" iyy="0.003" iyz="0.0002" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
