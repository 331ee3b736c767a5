<?xml version="1.0"?>
<!-- expect: joint[name=j1].origin.xyz | in `xyz` -->
<robot name="r">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="continuous">
    <origin xyz="0 0 abc" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="arm"/>
  </joint>
</robot>
