<?xml version="1.0"?>
<!-- A one-link leg written for codesign (not from example-robot-data): a 1 kg shank whose
     centre of mass hangs 0.5 m below a revolute hip (inertia 0.01 kg m^2 about its centre, so
     0.26 kg m^2 about the hip), with viscous joint damping 0.1 N m s/rad. It hangs at q = 0. -->
<robot name="leg">
  <link name="base"/>
  <link name="shank">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="hip" type="revolute">
    <parent link="base"/>
    <child link="shank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="100.0" velocity="20.0"/>
    <dynamics damping="0.1"/>
  </joint>
</robot>
