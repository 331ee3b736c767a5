<?xml version="1.0"?>
<!-- expect: tip | (leaves: left_finger, right_finger) -->
<robot name="r">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="left_finger"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="right_finger"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="arm"/></joint>
  <joint name="l" type="prismatic"><parent link="arm"/><child link="left_finger"/><limit lower="0" upper="0.04"/></joint>
  <joint name="r" type="prismatic"><parent link="arm"/><child link="right_finger"/><limit lower="0" upper="0.04"/></joint>
</robot>
