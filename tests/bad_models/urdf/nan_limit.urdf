<?xml version="1.0"?>
<!-- expect: joint[name=j1].limit.upper | NaN -->
<robot name="r">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><limit lower="-1" upper="NaN" effort="1" velocity="1"/></joint>
</robot>
