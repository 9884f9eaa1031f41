#!/usr/bin/env python3
"""An N-link spatial chain as a URDF (bench/robots/run.sh): revolute joints whose axes cycle
through z, y, x, y, each link 0.1 m long with a small rpy twist, a full inertia tensor and an
offset centre of mass, and a tool frame at the end. Usage: spatial_chain.py N > chainN.urdf"""
import sys

n = int(sys.argv[1])
axes = ["0 0 1", "0 1 0", "1 0 0", "0 1 0"]
out = ['<?xml version="1.0"?>', f'<robot name="spatial_chain{n}">', '  <link name="base"/>']
for i in range(1, n + 1):
    m = 1.0 / (1 + 0.1 * i)
    out.append(f'''  <link name="link{i}">
    <inertial>
      <origin xyz="0.01 0.005 0.05" rpy="0 0 0"/>
      <mass value="{m:.4f}"/>
      <inertia ixx="{0.001 * m:.6f}" ixy="0.00001" ixz="0.00002" iyy="{0.0012 * m:.6f}" iyz="0.00001" izz="{0.0005 * m:.6f}"/>
    </inertial>
  </link>''')
    parent = "base" if i == 1 else f"link{i - 1}"
    z = 0.0 if i == 1 else 0.1
    out.append(f'''  <joint name="joint{i}" type="revolute">
    <parent link="{parent}"/>
    <child link="link{i}"/>
    <origin xyz="0 0 {z}" rpy="0.1 0 0.2"/>
    <axis xyz="{axes[(i - 1) % 4]}"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>''')
out.append(f'''  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link{n}"/>
    <child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>''')
print("\n".join(out))
