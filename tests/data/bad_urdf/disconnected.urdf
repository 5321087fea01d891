<?xml version="1.0"?>
<!-- base and other_tip are on different branches below root: no chain from base to other_tip -->
<robot name="bad">
  <link name="root"/>
  <link name="base"/>
  <link name="tip"/>
  <link name="other_tip"/>
  <joint name="j0" type="fixed"><parent link="root"/><child link="base"/></joint>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="10"/></joint>
  <joint name="j2" type="revolute"><parent link="root"/><child link="other_tip"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="10"/></joint>
</robot>
