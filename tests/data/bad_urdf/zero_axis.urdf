<?xml version="1.0"?>
<!-- an axis of zero length -->
<robot name="bad">
  <link name="base"/>
  <link name="mid"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="mid"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" velocity="1" effort="10"/></joint>
  <joint name="j2" type="revolute"><parent link="mid"/><child link="tip"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="10"/></joint>
</robot>
