<?xml version="1.0"?>
<!-- bench/robots/spatial_chain.py 20: the 20-link spatial chain of docs/performance.md, which pfgen refused before issue 30 (a folded coefficient left double's range). -->
<robot name="spatial_chain20">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.9091"/>
      <inertia ixx="0.000909" ixy="0.00001" ixz="0.00002" iyy="0.001091" iyz="0.00001" izz="0.000455"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.0" rpy="0.1 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.8333"/>
      <inertia ixx="0.000833" ixy="0.00001" ixz="0.00002" iyy="0.001000" iyz="0.00001" izz="0.000417"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.7692"/>
      <inertia ixx="0.000769" ixy="0.00001" ixz="0.00002" iyy="0.000923" iyz="0.00001" izz="0.000385"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.7143"/>
      <inertia ixx="0.000714" ixy="0.00001" ixz="0.00002" iyy="0.000857" iyz="0.00001" izz="0.000357"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.6667"/>
      <inertia ixx="0.000667" ixy="0.00001" ixz="0.00002" iyy="0.000800" iyz="0.00001" izz="0.000333"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.6250"/>
      <inertia ixx="0.000625" ixy="0.00001" ixz="0.00002" iyy="0.000750" iyz="0.00001" izz="0.000313"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.5882"/>
      <inertia ixx="0.000588" ixy="0.00001" ixz="0.00002" iyy="0.000706" iyz="0.00001" izz="0.000294"/>
    </inertial>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link8">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.5556"/>
      <inertia ixx="0.000556" ixy="0.00001" ixz="0.00002" iyy="0.000667" iyz="0.00001" izz="0.000278"/>
    </inertial>
  </link>
  <joint name="joint8" type="revolute">
    <parent link="link7"/>
    <child link="link8"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link9">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.5263"/>
      <inertia ixx="0.000526" ixy="0.00001" ixz="0.00002" iyy="0.000632" iyz="0.00001" izz="0.000263"/>
    </inertial>
  </link>
  <joint name="joint9" type="revolute">
    <parent link="link8"/>
    <child link="link9"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link10">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.5000"/>
      <inertia ixx="0.000500" ixy="0.00001" ixz="0.00002" iyy="0.000600" iyz="0.00001" izz="0.000250"/>
    </inertial>
  </link>
  <joint name="joint10" type="revolute">
    <parent link="link9"/>
    <child link="link10"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link11">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.4762"/>
      <inertia ixx="0.000476" ixy="0.00001" ixz="0.00002" iyy="0.000571" iyz="0.00001" izz="0.000238"/>
    </inertial>
  </link>
  <joint name="joint11" type="revolute">
    <parent link="link10"/>
    <child link="link11"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link12">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.4545"/>
      <inertia ixx="0.000455" ixy="0.00001" ixz="0.00002" iyy="0.000545" iyz="0.00001" izz="0.000227"/>
    </inertial>
  </link>
  <joint name="joint12" type="revolute">
    <parent link="link11"/>
    <child link="link12"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link13">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.4348"/>
      <inertia ixx="0.000435" ixy="0.00001" ixz="0.00002" iyy="0.000522" iyz="0.00001" izz="0.000217"/>
    </inertial>
  </link>
  <joint name="joint13" type="revolute">
    <parent link="link12"/>
    <child link="link13"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link14">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.4167"/>
      <inertia ixx="0.000417" ixy="0.00001" ixz="0.00002" iyy="0.000500" iyz="0.00001" izz="0.000208"/>
    </inertial>
  </link>
  <joint name="joint14" type="revolute">
    <parent link="link13"/>
    <child link="link14"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link15">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.4000"/>
      <inertia ixx="0.000400" ixy="0.00001" ixz="0.00002" iyy="0.000480" iyz="0.00001" izz="0.000200"/>
    </inertial>
  </link>
  <joint name="joint15" type="revolute">
    <parent link="link14"/>
    <child link="link15"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link16">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.3846"/>
      <inertia ixx="0.000385" ixy="0.00001" ixz="0.00002" iyy="0.000462" iyz="0.00001" izz="0.000192"/>
    </inertial>
  </link>
  <joint name="joint16" type="revolute">
    <parent link="link15"/>
    <child link="link16"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link17">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.3704"/>
      <inertia ixx="0.000370" ixy="0.00001" ixz="0.00002" iyy="0.000444" iyz="0.00001" izz="0.000185"/>
    </inertial>
  </link>
  <joint name="joint17" type="revolute">
    <parent link="link16"/>
    <child link="link17"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link18">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.3571"/>
      <inertia ixx="0.000357" ixy="0.00001" ixz="0.00002" iyy="0.000429" iyz="0.00001" izz="0.000179"/>
    </inertial>
  </link>
  <joint name="joint18" type="revolute">
    <parent link="link17"/>
    <child link="link18"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link19">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.3448"/>
      <inertia ixx="0.000345" ixy="0.00001" ixz="0.00002" iyy="0.000414" iyz="0.00001" izz="0.000172"/>
    </inertial>
  </link>
  <joint name="joint19" type="revolute">
    <parent link="link18"/>
    <child link="link19"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="link20">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="0.3333"/>
      <inertia ixx="0.000333" ixy="0.00001" ixz="0.00002" iyy="0.000400" iyz="0.00001" izz="0.000167"/>
    </inertial>
  </link>
  <joint name="joint20" type="revolute">
    <parent link="link19"/>
    <child link="link20"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link20"/>
    <child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>
