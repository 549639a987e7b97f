<?xml version="1.0"?>
<!--
  KUKA LWR-IV (LWR 4), the built-in robot model of tcmpc (`model: kuka_lwr4`).

  Written for tcmpc from published facts; no third-party model file was copied.

  Kinematics: the standard Denavit-Hartenberg table of the LWR-IV (alpha = +90, -90, -90, +90, +90, -90, 0 deg;
  a = 0; d = 0.3105, 0, 0.400, 0, 0.390, 0, 0.078 m; theta_i = q_i, no offsets), written as a chain of frames
  that are parallel at q = 0 ("candle": the arm straight up) and offset along +z, with joint axes
  z, -y, z, +y, z, -y, z. The pitch axes A2, A3, A5 sit 0.3105, 0.7105 and 1.1005 m above the base and the
  mounting flange 1.1785 m above it. Where a roll joint sits along its link does not change the kinematics;
  here A1 is 0.11 m above the base, E1 0.2 m above A2, A4 0.2 m above A3 and A6 at the flange.

  Limits: positions +-170 deg (A1, E1, A4, A6) and +-120 deg (A2, A3, A5); velocities 110, 110, 128, 128, 204,
  184, 184 deg/s and torques 176, 176, 100, 100, 100, 38, 38 Nm (the LWR-IV data as given in several public
  descriptions of the robot). URDF units: rad, rad/s, Nm.

  Inertial parameters: no public per-link set is both identified and physically consistent, so each link is a
  solid body of uniform density (a cylinder or a sphere) placed where the link's material is, with a plausible
  mass; the total is 15.9 kg, close to the robot's nominal 16 kg. Each inertia is the solid body's about
  its centre of mass, so every link has a positive mass, a positive-definite inertia and principal moments that
  satisfy the triangle inequality. Rotor inertia and friction are not modelled (a URDF cannot hold them).
  Check: the first moment of links 2-7 about A2 with the arm stretched horizontally is about 4.4 kg m
  (43 Nm of gravity torque on A2), within the range public dynamic models give (3.4-4.4 kg m).

  Collision: capsules of radius 0.07 m between the drive housings of each segment (the housings of A2, A3
  and A5 bulge 0.04-0.06 m to the side of the arm's axis), a sphere of radius 0.08 m for the wrist and a disc
  under the flange. URDF has no capsule: each is a cylinder capped by two spheres of its radius, which tcmpc
  loads back as one capsule.
-->
<robot name="kuka_lwr4">
  <link name="base_link">
    <!-- 3.6 kg, solid cylinder r 0.07 m, length 0.11 m (the base housing with the A1 drive) -->
    <inertial>
      <origin xyz="0 0 0.055"/>
      <mass value="3.6"/>
      <inertia ixx="0.00804" ixy="0" ixz="0" iyy="0.00804" iyz="0" izz="0.00882"/>
    </inertial>
    <collision><origin xyz="0 0 0.055"/><geometry><cylinder radius="0.07" length="0.11"/></geometry></collision>
  </link>
  <joint name="A1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 110 deg/s, 176 Nm -->
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="1.91986217719376" effort="176"/>
  </joint>
  <link name="link_1">
    <!-- 2.3 kg, solid cylinder r 0.06 m along the segment from the A1 frame to the A2 drive housing, which sits 0.06 m off the arm axis -->
    <inertial>
      <origin xyz="0 0.03 0.10025"/>
      <mass value="2.3"/>
      <inertia ixx="0.010465" ixy="0" ixz="0" iyy="0.00994518" iyz="-0.00173721" izz="0.00465986"/>
    </inertial>
    <!-- capsule r 0.07 from (0 0 0) to (0 0.06 0.2005): a cylinder capped by two spheres -->
    <collision><origin xyz="0 0.03 0.10025" rpy="-0.29077 0 0"/><geometry><cylinder radius="0.07" length="0.209285"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0 0.06 0.2005"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="A2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.2005" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- +-120 deg, 110 deg/s, 176 Nm -->
    <limit lower="-2.0943951023932" upper="2.0943951023932" velocity="1.91986217719376" effort="176"/>
  </joint>
  <link name="link_2">
    <!-- 2.3 kg, solid cylinder r 0.06 m from the A2 housing (0.06 m off axis, other side) to the E1 frame -->
    <inertial>
      <origin xyz="0 -0.03 0.1"/>
      <mass value="2.3"/>
      <inertia ixx="0.0104267" ixy="0" ixz="0" iyy="0.00990758" iyz="-0.00173028" izz="0.00465908"/>
    </inertial>
    <!-- capsule r 0.07 from (0 -0.06 0) to (0 0 0.2): a cylinder capped by two spheres -->
    <collision><origin xyz="0 -0.03 0.1" rpy="-0.291457 0 0"/><geometry><cylinder radius="0.07" length="0.208806"/></geometry></collision>
    <collision><origin xyz="0 -0.06 0"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0 0 0.2"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="E1" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 128 deg/s, 100 Nm -->
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="2.23402144255274" effort="100"/>
  </joint>
  <link name="link_3">
    <!-- 2.3 kg, solid cylinder r 0.06 m from the E1 frame to the A3 drive housing, 0.06 m off axis -->
    <inertial>
      <origin xyz="0 -0.03 0.1"/>
      <mass value="2.3"/>
      <inertia ixx="0.0104267" ixy="0" ixz="0" iyy="0.00990758" iyz="0.00173028" izz="0.00465908"/>
    </inertial>
    <!-- capsule r 0.07 from (0 0 0) to (0 -0.06 0.2): a cylinder capped by two spheres -->
    <collision><origin xyz="0 -0.03 0.1" rpy="0.291457 0 0"/><geometry><cylinder radius="0.07" length="0.208806"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0 -0.06 0.2"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="A3" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-120 deg, 128 deg/s, 100 Nm -->
    <limit lower="-2.0943951023932" upper="2.0943951023932" velocity="2.23402144255274" effort="100"/>
  </joint>
  <link name="link_4">
    <!-- 2.3 kg, solid cylinder r 0.06 m from the A3 housing (other side) to the A4 frame -->
    <inertial>
      <origin xyz="0 0.03 0.1"/>
      <mass value="2.3"/>
      <inertia ixx="0.0104267" ixy="0" ixz="0" iyy="0.00990758" iyz="0.00173028" izz="0.00465908"/>
    </inertial>
    <!-- capsule r 0.07 from (0 0.06 0) to (0 0 0.2): a cylinder capped by two spheres -->
    <collision><origin xyz="0 0.03 0.1" rpy="0.291457 0 0"/><geometry><cylinder radius="0.07" length="0.208806"/></geometry></collision>
    <collision><origin xyz="0 0.06 0"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0 0 0.2"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="A4" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 204 deg/s, 100 Nm -->
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="3.56047167406843" effort="100"/>
  </joint>
  <link name="link_5">
    <!-- 1.5 kg, solid cylinder r 0.055 m from the A4 frame to the A5 housing, 0.04 m off axis -->
    <inertial>
      <origin xyz="0 0.02 0.095"/>
      <mass value="1.5"/>
      <inertia ixx="0.00584688" ixy="0" ixz="0" iyy="0.00569502" iyz="-0.00072132" izz="0.00242061"/>
    </inertial>
    <!-- capsule r 0.07 from (0 0 0) to (0 0.04 0.19): a cylinder capped by two spheres -->
    <collision><origin xyz="0 0.02 0.095" rpy="-0.207496 0 0"/><geometry><cylinder radius="0.07" length="0.194165"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0 0.04 0.19"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="A5" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- +-120 deg, 184 deg/s, 38 Nm -->
    <limit lower="-2.0943951023932" upper="2.0943951023932" velocity="3.21140582366957" effort="38"/>
  </joint>
  <link name="link_6">
    <!-- 1.4 kg, solid sphere r 0.07 m: the wrist housing with the A5 and A6 drives -->
    <inertial>
      <origin xyz="0 -0.01 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.002744" ixy="0" ixz="0" iyy="0.002744" iyz="0" izz="0.002744"/>
    </inertial>
    <collision><origin xyz="0 -0.01 0"/><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <joint name="A6" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 184 deg/s, 38 Nm -->
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="3.21140582366957" effort="38"/>
  </joint>
  <link name="link_7">
    <!-- 0.2 kg, solid disc r 0.04 m, 0.03 m thick, under the mounting flange -->
    <inertial>
      <origin xyz="0 0 -0.015"/>
      <mass value="0.2"/>
      <inertia ixx="9.5e-05" ixy="0" ixz="0" iyy="9.5e-05" iyz="0" izz="0.00016"/>
    </inertial>
    <collision><origin xyz="0 0 -0.025"/><geometry><cylinder radius="0.04" length="0.05"/></geometry></collision>
  </link>
  <!-- the mounting flange: tools are placed in this frame (z out of the flange) -->
  <joint name="flange_mount" type="fixed">
    <parent link="link_7"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
