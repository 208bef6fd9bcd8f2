<?xml version="1.0"?>
<!--
  Barrett WAM 7-DoF, written from shared/wam7-parameters.md (docs/model.md explains every number).

  Kinematics: Barrett's DH table (Spong: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)).
    Joint i+1 sits at origin (a_i, 0, d_i), rpy (alpha_i, 0, 0) in link i and turns about z,
    so the URDF frame of link i is DH frame i-1 turned by theta_i.
  Dynamics: libbarrett wam7w.conf ("From inertial specifications Sept 2008"). COM and inertia
    are given in DH frame i, so link i's inertial origin is (a_i, 0, d_i) + Rx(alpha_i) com_i
    with rpy (alpha_i, 0, 0), and the inertia tensor is Barrett's, unrotated.
  Limits: WAM User's Manual D1001, Table 6. Effort: peak torques from the puck current limits.
    Velocity limits are not part of the published set: 10 rad/s is a generous bound, not
    Barrett's number.
  Shapes: plain cylinders and spheres, for rendering and contact detection only.
-->
<robot name="wam7">
  <material name="wam_grey"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="wam_dark"><color rgba="0.25 0.25 0.28 1"/></material>

  <!-- Base: DH frame 0, at the shoulder (J1/J2 axes intersect here). Fixed to the world. -->
  <link name="wam_base">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="9.97"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.2"/></geometry>
      <material name="wam_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.2"/></geometry>
    </collision>
  </link>

  <!-- Link 1: base yaw. DH a=0, alpha=-pi/2, d=0. -->
  <joint name="wam_j1" type="revolute">
    <parent link="wam_base"/>
    <child link="wam_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="82.1" velocity="10"/>
  </joint>
  <link name="wam_link1">
    <inertial>
      <origin xyz="-0.00443 -0.00066 -0.12189" rpy="-1.5707963267948966 0 0"/>
      <mass value="10.7677"/>
      <inertia ixx="0.13488033" ixy="-0.00213041" ixz="-0.00012485"
               iyy="0.11328369" iyz="0.00068555" izz="0.09046330"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
    </collision>
  </link>

  <!-- Link 2: base pitch. DH a=0, alpha=+pi/2, d=0. -->
  <joint name="wam_j2" type="revolute">
    <parent link="wam_link1"/>
    <child link="wam_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="109.5" velocity="10"/>
  </joint>
  <link name="wam_link2">
    <inertial>
      <origin xyz="-0.00237 -0.01542 0.03106" rpy="1.5707963267948966 0 0"/>
      <mass value="3.8749"/>
      <inertia ixx="0.02140958" ixy="0.00027172" ixz="0.00002461"
               iyy="0.01377875" iyz="-0.00181920" izz="0.01558906"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.16"/></geometry>
      <material name="wam_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.16"/></geometry>
    </collision>
  </link>

  <!-- Link 3: twist, the upper arm. DH a=0.045, alpha=-pi/2, d=0.55. -->
  <joint name="wam_j3" type="revolute">
    <parent link="wam_link2"/>
    <child link="wam_link3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="65.2" velocity="10"/>
  </joint>
  <link name="wam_link3">
    <inertial>
      <origin xyz="0.00674 0.00003 0.34249" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.8023"/>
      <inertia ixx="0.05911077" ixy="-0.00249612" ixz="0.00000738"
               iyy="0.00324550" iyz="-0.00001767" izz="0.05927043"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
    </collision>
  </link>

  <!-- Link 4: elbow and forearm. DH a=-0.045, alpha=+pi/2, d=0.
       The forearm runs along -y of this frame (DH z4), 0.30 m to the wrist. -->
  <joint name="wam_j4" type="revolute">
    <parent link="wam_link3"/>
    <child link="wam_link4"/>
    <origin xyz="0.045 0 0.55" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.1" effort="31.2" velocity="10"/>
  </joint>
  <link name="wam_link4">
    <inertial>
      <origin xyz="-0.03946592 -0.11927695 0.00006822" rpy="1.5707963267948966 0 0"/>
      <mass value="2.17266212"/>
      <inertia ixx="0.01067491" ixy="0.00004503" ixz="-0.00135557"
               iyy="0.01058659" iyz="-0.00011002" izz="0.00282036"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
      <material name="wam_dark"/>
    </visual>
    <visual>
      <origin xyz="-0.045 -0.15 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.045 -0.15 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
    </collision>
  </link>

  <!-- Link 5: wrist yaw, about the forearm axis. DH a=0, alpha=-pi/2, d=0.30. -->
  <joint name="wam_j5" type="revolute">
    <parent link="wam_link4"/>
    <child link="wam_link5"/>
    <origin xyz="-0.045 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.76" upper="1.24" effort="12.4" velocity="10"/>
  </joint>
  <link name="wam_link5">
    <inertial>
      <origin xyz="0.00005483 0.00148493 0.27113714" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.35655692"/>
      <inertia ixx="0.00037112" ixy="-0.00000008" ixz="-0.00000003"
               iyy="0.00019434" iyz="-0.00001613" izz="0.00038209"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04"/></geometry>
      <material name="wam_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04"/></geometry>
    </collision>
  </link>

  <!-- Link 6: wrist pitch, at the wrist centre. DH a=0, alpha=+pi/2, d=0. -->
  <joint name="wam_j6" type="revolute">
    <parent link="wam_link5"/>
    <child link="wam_link6"/>
    <origin xyz="0 0 0.3" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="12.4" velocity="10"/>
  </joint>
  <link name="wam_link6">
    <inertial>
      <origin xyz="-0.00005923 -0.02419052 -0.01686123" rpy="1.5707963267948966 0 0"/>
      <mass value="0.40915886"/>
      <inertia ixx="0.00054889" ixy="0.00000019" ixz="-0.00000010"
               iyy="0.00023846" iyz="-0.00004430" izz="0.00045133"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>

  <!-- Link 7: wrist twist and tool flange. DH a=0, alpha=0, d=0.0609. -->
  <joint name="wam_j7" type="revolute">
    <parent link="wam_link6"/>
    <child link="wam_link7"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="2.2" velocity="10"/>
  </joint>
  <link name="wam_link7">
    <inertial>
      <origin xyz="0.00014836 0.00007252 0.05754815" rpy="0 0 0"/>
      <mass value="0.07548270"/>
      <inertia ixx="0.00003911" ixy="0.00000019" ixz="0"
               iyy="0.00003877" iyz="0" izz="0.00007614"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="wam_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
    </collision>
  </link>

  <!-- Tool frame: DH frame 7, on the flange. A massless frame in spirit; the 1 mg inertial is
       only there because every link needs one (PyBullet gives a link without it 1 kg). -->
  <joint name="wam_tool_joint" type="fixed">
    <parent link="wam_link7"/>
    <child link="wam_tool"/>
    <origin xyz="0 0 0.0609" rpy="0 0 0"/>
  </joint>
  <link name="wam_tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.000001"/>
      <inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/>
    </inertial>
  </link>
</robot>
