<?xml version="1.0"?>
<!-- expect: robot | form a loop -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="ab" type="continuous"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="continuous"><parent link="b"/><child link="a"/></joint>
</robot>
