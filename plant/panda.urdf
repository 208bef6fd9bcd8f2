<?xml version="1.0"?>
<!--
  Franka Emika Panda, written from published numbers (docs/model.md explains every one).

  Kinematics: Franka's "Robot and interface specifications", the modified DH table (Craig:
    T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)). Joint i sits at origin
    (a_{i-1}, -d_i sin(alpha_{i-1}), d_i cos(alpha_{i-1})), rpy (alpha_{i-1}, 0, 0) in link i-1
    and turns about z, so the URDF frame of link i is DH frame i.
  Limits: the same specification (positions, velocities, torques 87 N m for joints 1-4, 12 N m
    for joints 5-7).
  Dynamics: Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, "Dynamic Identification of the
    Franka Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based
    Optimization", IEEE RA-L 4(4), 2019, supplementary tables VIII and IX: per link the mass,
    the centre of mass in DH frame i and the inertia about it (axes of frame i). Link 1's centre
    of mass along z does not act on the dynamics (its only joint turns about z); the table gives 0.
  Hand: a rigid body at the flange (no fingers), turned -45 deg about z as mounted. Its mass,
    0.73 kg, is the one Franka's ROS description (franka_description) gives the hand; its
    inertia is that of a solid box of the hand's outline (0.21 x 0.07 x 0.08 m) about a centre
    of mass 40 mm above the flange: an estimate, not an identification.
  Shapes: plain cylinders and boxes, for rendering and contact detection only.
-->
<robot name="panda">
  <material name="panda_white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="panda_dark"><color rgba="0.25 0.25 0.28 1"/></material>

  <!-- Base: DH frame 0, on the mounting flange. Fixed to the world (not identified: nominal). -->
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.04 0 0.05" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.013" ixy="0" ixz="0" iyy="0.017" iyz="0" izz="0.020"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
      <material name="panda_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.02 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
    </collision>
  </link>

  <!-- Joint 1: DH a = 0, d = 0.333, alpha = 0. -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 0" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772"
               iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1665" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1665" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
  </link>

  <!-- Joint 2: DH a = 0, d = 0, alpha = -pi/2. -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254"
               iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
    </collision>
  </link>

  <!-- Joint 3: DH a = 0, d = 0.316, alpha = pi/2. -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396"
               iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
  </link>

  <!-- Joint 4: DH a = 0.0825, d = 0, alpha = pi/2. -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332"
               iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual>
      <origin xyz="-0.04 0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="-0.04 0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- Joint 5: DH a = -0.0825, d = 0.384, alpha = -pi/2. -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037"
               iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual>
      <origin xyz="0 0.04 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.26"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0.04 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.26"/></geometry>
    </collision>
  </link>

  <!-- Joint 6: DH a = 0, d = 0, alpha = pi/2. -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158"
               iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>

  <!-- Joint 7: DH a = 0.088, d = 0, alpha = pi/2. -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196"
               iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>

  <!-- Flange: DH a = 0, d = 0.107, alpha = 0 after joint 7. -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.000001"/>
      <inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/>
    </inertial>
  </link>

  <!-- Hand: fixed at the flange, turned -pi/4 about z as Franka mounts it. -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.0006874166667" ixy="0" ixz="0" iyy="0.003072083333" iyz="0" izz="0.002980833333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.21 0.07 0.08"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.21 0.07 0.08"/></geometry>
    </collision>
  </link>

  <!-- Tool frame: between the fingertips, 0.1034 m from the flange along z (Franka's TCP of the
       hand). A massless frame in spirit, with the 1 mg every link needs. -->
  <joint name="panda_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <link name="panda_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.000001"/>
      <inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/>
    </inertial>
  </link>
</robot>
