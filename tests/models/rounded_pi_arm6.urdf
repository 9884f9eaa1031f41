<?xml version="1.0"?>
<!-- A test arm whose joint origins write pi as 3.14159265359 and pi/2 as 1.57079632679, as many vendor URDFs do (issue 30): link transforms whose rounding residues multiply along the chain. -->
<robot name="rounded_pi_arm6">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1" rpy="0 0 0"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.05 0.0 0.2" rpy="1.57079632679 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <link name="l2"><inertial><origin xyz="0.01 0.02 0.1" rpy="0 0 0"/><mass value="1.1"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0.0 0.2" rpy="0 0 3.14159265359"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <link name="l3"><inertial><origin xyz="0.01 0.02 0.1" rpy="0 0 0"/><mass value="1.2"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.05 0.0 0.2" rpy="-1.57079632679 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <link name="l4"><inertial><origin xyz="0.01 0.02 0.1" rpy="0 0 0"/><mass value="1.3"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.05 0.0 0.2" rpy="0 1.57079632679 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <link name="l5"><inertial><origin xyz="0.01 0.02 0.1" rpy="0 0 0"/><mass value="1.4"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0.05 0.0 0.2" rpy="3.14159265359 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <link name="l6"><inertial><origin xyz="0.01 0.02 0.1" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="0.05 0.0 0.2" rpy="0 -1.57079632679 3.14159265359"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <link name="tool"/><joint name="jt" type="fixed"><parent link="l6"/><child link="tool"/><origin xyz="0 0 0.1" rpy="1.57079632679 0 0"/></joint>
</robot>
