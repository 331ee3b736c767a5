<?xml version="1.0"?>
<!-- expect: joint[name=j1].type | a planar joint is not supported -->
<robot name="r">
  <link name="world"/>
  <link name="body"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="planar">
    <parent link="world"/>
    <child link="body"/>
  </joint>
</robot>
