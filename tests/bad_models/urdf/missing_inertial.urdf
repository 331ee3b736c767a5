<?xml version="1.0"?>
<!-- expect: link[name=arm].inertial | has no `<inertial>` -->
<robot name="r">
  <link name="base"/>
  <link name="arm"/>
  <joint name="j1" type="continuous">
    <parent link="base"/>
    <child link="arm"/>
  </joint>
</robot>
