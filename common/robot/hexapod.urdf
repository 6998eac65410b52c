<?xml version="1.0"?>
<!-- gaitmap hexapod: written for this project from the tables of the hexapod specification
     (links, masses, inertias, joints, limits). Collision shapes are primitives sized to the
     original meshes' bounding boxes; the tibia ends in a foot sphere whose extreme point is the
     kinematic foot point (0.14735, 0, 0). Frames: z up, leg i mounted at yaw (i-1)*60 deg. -->
<robot name="gaitmap_hexapod">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -6.8e-4" rpy="0 0 0"/>
      <mass value="1.32"/>
      <inertia ixx="5.25450858e-3" ixy="0" ixz="0" iyy="5.25450858e-3" iyz="0" izz="1.014754381e-2"/>
    </inertial>
    <collision name="base_plate">
      <origin xyz="0 0 0.0016" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1378" length="0.0485"/></geometry>
    </collision>
  </link>
  <!-- leg 1: mounted at yaw 0 deg -->
  <link name="coxa_1">
    <inertial>
      <origin xyz="4.992e-2 -1.4e-4 1.457e-2" rpy="0 0 0"/>
      <mass value="0.14645"/>
      <inertia ixx="6.022825e-5" ixy="-6.48e-8" ixz="9.3057e-7" iyy="6.045029e-5" iyz="-3.6292e-7" izz="4.572503e-5"/>
    </inertial>
    <collision name="coxa">
      <origin xyz="0.03540 0.00075 0.01705" rpy="0 0 0"/>
      <geometry><box size="0.07580 0.04850 0.06210"/></geometry>
    </collision>
  </link>
  <link name="femur_1">
    <inertial>
      <origin xyz="5.478e-2 -3.96e-3 0" rpy="0 0 0"/>
      <mass value="0.05752"/>
      <inertia ixx="3.892883e-5" ixy="1.70637e-6" ixz="0" iyy="1.247624e-4" iyz="0" izz="9.600355e-5"/>
    </inertial>
    <collision name="femur">
      <origin xyz="0.05100 0.00000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.13400 0.03700 0.05500"/></geometry>
    </collision>
  </link>
  <link name="tibia_1">
    <inertial>
      <origin xyz="3.309e-2 7.96e-3 -2.0e-5" rpy="0 0 0"/>
      <mass value="0.15389"/>
      <inertia ixx="3.190588e-5" ixy="1.07087e-5" ixz="-1.0337e-7" iyy="1.8900301e-4" iyz="4.968e-8" izz="1.9268424e-4"/>
    </inertial>
    <collision name="tibia_knee">
      <origin xyz="0.01850 0.00650 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06300 0.04300 0.04000"/></geometry>
    </collision>
    <collision name="tibia_shank">
      <origin xyz="0.08000 0.01000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06000 0.02000 0.02600"/></geometry>
    </collision>
    <collision name="tibia_tip">
      <origin xyz="0.12400 0.00350 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.02800 0.01300 0.01200"/></geometry>
    </collision>
    <collision name="foot">
      <origin xyz="0.14135 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.006"/></geometry>
    </collision>
  </link>
  <joint name="coxa_joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_1"/>
    <origin xyz="0.12529000 0.00000000 -0.014" rpy="0 0 0.000000000000000"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="3.464" velocity="7.686"/>
  </joint>
  <joint name="femur_joint_1" type="revolute">
    <parent link="coxa_1"/>
    <child link="femur_1"/>
    <origin xyz="0.05317 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.269" effort="5.194" velocity="5.289"/>
  </joint>
  <joint name="tibia_joint_1" type="revolute">
    <parent link="femur_1"/>
    <child link="tibia_1"/>
    <origin xyz="0.10188 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.269" effort="3.464" velocity="7.686"/>
  </joint>
  <!-- leg 2: mounted at yaw 60 deg -->
  <link name="coxa_2">
    <inertial>
      <origin xyz="4.992e-2 -1.4e-4 1.457e-2" rpy="0 0 0"/>
      <mass value="0.14645"/>
      <inertia ixx="6.022825e-5" ixy="-6.48e-8" ixz="9.3057e-7" iyy="6.045029e-5" iyz="-3.6292e-7" izz="4.572503e-5"/>
    </inertial>
    <collision name="coxa">
      <origin xyz="0.03540 0.00075 0.01705" rpy="0 0 0"/>
      <geometry><box size="0.07580 0.04850 0.06210"/></geometry>
    </collision>
  </link>
  <link name="femur_2">
    <inertial>
      <origin xyz="5.478e-2 -3.96e-3 0" rpy="0 0 0"/>
      <mass value="0.05752"/>
      <inertia ixx="3.892883e-5" ixy="1.70637e-6" ixz="0" iyy="1.247624e-4" iyz="0" izz="9.600355e-5"/>
    </inertial>
    <collision name="femur">
      <origin xyz="0.05100 0.00000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.13400 0.03700 0.05500"/></geometry>
    </collision>
  </link>
  <link name="tibia_2">
    <inertial>
      <origin xyz="3.309e-2 7.96e-3 -2.0e-5" rpy="0 0 0"/>
      <mass value="0.15389"/>
      <inertia ixx="3.190588e-5" ixy="1.07087e-5" ixz="-1.0337e-7" iyy="1.8900301e-4" iyz="4.968e-8" izz="1.9268424e-4"/>
    </inertial>
    <collision name="tibia_knee">
      <origin xyz="0.01850 0.00650 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06300 0.04300 0.04000"/></geometry>
    </collision>
    <collision name="tibia_shank">
      <origin xyz="0.08000 0.01000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06000 0.02000 0.02600"/></geometry>
    </collision>
    <collision name="tibia_tip">
      <origin xyz="0.12400 0.00350 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.02800 0.01300 0.01200"/></geometry>
    </collision>
    <collision name="foot">
      <origin xyz="0.14135 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.006"/></geometry>
    </collision>
  </link>
  <joint name="coxa_joint_2" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_2"/>
    <origin xyz="0.06264500 0.10850432 -0.014" rpy="0 0 1.047197551196598"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="3.464" velocity="7.686"/>
  </joint>
  <joint name="femur_joint_2" type="revolute">
    <parent link="coxa_2"/>
    <child link="femur_2"/>
    <origin xyz="0.05317 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.269" effort="5.194" velocity="5.289"/>
  </joint>
  <joint name="tibia_joint_2" type="revolute">
    <parent link="femur_2"/>
    <child link="tibia_2"/>
    <origin xyz="0.10188 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.269" effort="3.464" velocity="7.686"/>
  </joint>
  <!-- leg 3: mounted at yaw 120 deg -->
  <link name="coxa_3">
    <inertial>
      <origin xyz="4.992e-2 -1.4e-4 1.457e-2" rpy="0 0 0"/>
      <mass value="0.14645"/>
      <inertia ixx="6.022825e-5" ixy="-6.48e-8" ixz="9.3057e-7" iyy="6.045029e-5" iyz="-3.6292e-7" izz="4.572503e-5"/>
    </inertial>
    <collision name="coxa">
      <origin xyz="0.03540 0.00075 0.01705" rpy="0 0 0"/>
      <geometry><box size="0.07580 0.04850 0.06210"/></geometry>
    </collision>
  </link>
  <link name="femur_3">
    <inertial>
      <origin xyz="5.478e-2 -3.96e-3 0" rpy="0 0 0"/>
      <mass value="0.05752"/>
      <inertia ixx="3.892883e-5" ixy="1.70637e-6" ixz="0" iyy="1.247624e-4" iyz="0" izz="9.600355e-5"/>
    </inertial>
    <collision name="femur">
      <origin xyz="0.05100 0.00000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.13400 0.03700 0.05500"/></geometry>
    </collision>
  </link>
  <link name="tibia_3">
    <inertial>
      <origin xyz="3.309e-2 7.96e-3 -2.0e-5" rpy="0 0 0"/>
      <mass value="0.15389"/>
      <inertia ixx="3.190588e-5" ixy="1.07087e-5" ixz="-1.0337e-7" iyy="1.8900301e-4" iyz="4.968e-8" izz="1.9268424e-4"/>
    </inertial>
    <collision name="tibia_knee">
      <origin xyz="0.01850 0.00650 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06300 0.04300 0.04000"/></geometry>
    </collision>
    <collision name="tibia_shank">
      <origin xyz="0.08000 0.01000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06000 0.02000 0.02600"/></geometry>
    </collision>
    <collision name="tibia_tip">
      <origin xyz="0.12400 0.00350 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.02800 0.01300 0.01200"/></geometry>
    </collision>
    <collision name="foot">
      <origin xyz="0.14135 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.006"/></geometry>
    </collision>
  </link>
  <joint name="coxa_joint_3" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_3"/>
    <origin xyz="-0.06264500 0.10850432 -0.014" rpy="0 0 2.094395102393195"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="3.464" velocity="7.686"/>
  </joint>
  <joint name="femur_joint_3" type="revolute">
    <parent link="coxa_3"/>
    <child link="femur_3"/>
    <origin xyz="0.05317 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.269" effort="5.194" velocity="5.289"/>
  </joint>
  <joint name="tibia_joint_3" type="revolute">
    <parent link="femur_3"/>
    <child link="tibia_3"/>
    <origin xyz="0.10188 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.269" effort="3.464" velocity="7.686"/>
  </joint>
  <!-- leg 4: mounted at yaw 180 deg -->
  <link name="coxa_4">
    <inertial>
      <origin xyz="4.992e-2 -1.4e-4 1.457e-2" rpy="0 0 0"/>
      <mass value="0.14645"/>
      <inertia ixx="6.022825e-5" ixy="-6.48e-8" ixz="9.3057e-7" iyy="6.045029e-5" iyz="-3.6292e-7" izz="4.572503e-5"/>
    </inertial>
    <collision name="coxa">
      <origin xyz="0.03540 0.00075 0.01705" rpy="0 0 0"/>
      <geometry><box size="0.07580 0.04850 0.06210"/></geometry>
    </collision>
  </link>
  <link name="femur_4">
    <inertial>
      <origin xyz="5.478e-2 -3.96e-3 0" rpy="0 0 0"/>
      <mass value="0.05752"/>
      <inertia ixx="3.892883e-5" ixy="1.70637e-6" ixz="0" iyy="1.247624e-4" iyz="0" izz="9.600355e-5"/>
    </inertial>
    <collision name="femur">
      <origin xyz="0.05100 0.00000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.13400 0.03700 0.05500"/></geometry>
    </collision>
  </link>
  <link name="tibia_4">
    <inertial>
      <origin xyz="3.309e-2 7.96e-3 -2.0e-5" rpy="0 0 0"/>
      <mass value="0.15389"/>
      <inertia ixx="3.190588e-5" ixy="1.07087e-5" ixz="-1.0337e-7" iyy="1.8900301e-4" iyz="4.968e-8" izz="1.9268424e-4"/>
    </inertial>
    <collision name="tibia_knee">
      <origin xyz="0.01850 0.00650 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06300 0.04300 0.04000"/></geometry>
    </collision>
    <collision name="tibia_shank">
      <origin xyz="0.08000 0.01000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06000 0.02000 0.02600"/></geometry>
    </collision>
    <collision name="tibia_tip">
      <origin xyz="0.12400 0.00350 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.02800 0.01300 0.01200"/></geometry>
    </collision>
    <collision name="foot">
      <origin xyz="0.14135 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.006"/></geometry>
    </collision>
  </link>
  <joint name="coxa_joint_4" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_4"/>
    <origin xyz="-0.12529000 0.00000000 -0.014" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="3.464" velocity="7.686"/>
  </joint>
  <joint name="femur_joint_4" type="revolute">
    <parent link="coxa_4"/>
    <child link="femur_4"/>
    <origin xyz="0.05317 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.269" effort="5.194" velocity="5.289"/>
  </joint>
  <joint name="tibia_joint_4" type="revolute">
    <parent link="femur_4"/>
    <child link="tibia_4"/>
    <origin xyz="0.10188 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.269" effort="3.464" velocity="7.686"/>
  </joint>
  <!-- leg 5: mounted at yaw 240 deg -->
  <link name="coxa_5">
    <inertial>
      <origin xyz="4.992e-2 -1.4e-4 1.457e-2" rpy="0 0 0"/>
      <mass value="0.14645"/>
      <inertia ixx="6.022825e-5" ixy="-6.48e-8" ixz="9.3057e-7" iyy="6.045029e-5" iyz="-3.6292e-7" izz="4.572503e-5"/>
    </inertial>
    <collision name="coxa">
      <origin xyz="0.03540 0.00075 0.01705" rpy="0 0 0"/>
      <geometry><box size="0.07580 0.04850 0.06210"/></geometry>
    </collision>
  </link>
  <link name="femur_5">
    <inertial>
      <origin xyz="5.478e-2 -3.96e-3 0" rpy="0 0 0"/>
      <mass value="0.05752"/>
      <inertia ixx="3.892883e-5" ixy="1.70637e-6" ixz="0" iyy="1.247624e-4" iyz="0" izz="9.600355e-5"/>
    </inertial>
    <collision name="femur">
      <origin xyz="0.05100 0.00000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.13400 0.03700 0.05500"/></geometry>
    </collision>
  </link>
  <link name="tibia_5">
    <inertial>
      <origin xyz="3.309e-2 7.96e-3 -2.0e-5" rpy="0 0 0"/>
      <mass value="0.15389"/>
      <inertia ixx="3.190588e-5" ixy="1.07087e-5" ixz="-1.0337e-7" iyy="1.8900301e-4" iyz="4.968e-8" izz="1.9268424e-4"/>
    </inertial>
    <collision name="tibia_knee">
      <origin xyz="0.01850 0.00650 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06300 0.04300 0.04000"/></geometry>
    </collision>
    <collision name="tibia_shank">
      <origin xyz="0.08000 0.01000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06000 0.02000 0.02600"/></geometry>
    </collision>
    <collision name="tibia_tip">
      <origin xyz="0.12400 0.00350 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.02800 0.01300 0.01200"/></geometry>
    </collision>
    <collision name="foot">
      <origin xyz="0.14135 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.006"/></geometry>
    </collision>
  </link>
  <joint name="coxa_joint_5" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_5"/>
    <origin xyz="-0.06264500 -0.10850432 -0.014" rpy="0 0 4.188790204786391"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="3.464" velocity="7.686"/>
  </joint>
  <joint name="femur_joint_5" type="revolute">
    <parent link="coxa_5"/>
    <child link="femur_5"/>
    <origin xyz="0.05317 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.269" effort="5.194" velocity="5.289"/>
  </joint>
  <joint name="tibia_joint_5" type="revolute">
    <parent link="femur_5"/>
    <child link="tibia_5"/>
    <origin xyz="0.10188 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.269" effort="3.464" velocity="7.686"/>
  </joint>
  <!-- leg 6: mounted at yaw 300 deg -->
  <link name="coxa_6">
    <inertial>
      <origin xyz="4.992e-2 -1.4e-4 1.457e-2" rpy="0 0 0"/>
      <mass value="0.14645"/>
      <inertia ixx="6.022825e-5" ixy="-6.48e-8" ixz="9.3057e-7" iyy="6.045029e-5" iyz="-3.6292e-7" izz="4.572503e-5"/>
    </inertial>
    <collision name="coxa">
      <origin xyz="0.03540 0.00075 0.01705" rpy="0 0 0"/>
      <geometry><box size="0.07580 0.04850 0.06210"/></geometry>
    </collision>
  </link>
  <link name="femur_6">
    <inertial>
      <origin xyz="5.478e-2 -3.96e-3 0" rpy="0 0 0"/>
      <mass value="0.05752"/>
      <inertia ixx="3.892883e-5" ixy="1.70637e-6" ixz="0" iyy="1.247624e-4" iyz="0" izz="9.600355e-5"/>
    </inertial>
    <collision name="femur">
      <origin xyz="0.05100 0.00000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.13400 0.03700 0.05500"/></geometry>
    </collision>
  </link>
  <link name="tibia_6">
    <inertial>
      <origin xyz="3.309e-2 7.96e-3 -2.0e-5" rpy="0 0 0"/>
      <mass value="0.15389"/>
      <inertia ixx="3.190588e-5" ixy="1.07087e-5" ixz="-1.0337e-7" iyy="1.8900301e-4" iyz="4.968e-8" izz="1.9268424e-4"/>
    </inertial>
    <collision name="tibia_knee">
      <origin xyz="0.01850 0.00650 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06300 0.04300 0.04000"/></geometry>
    </collision>
    <collision name="tibia_shank">
      <origin xyz="0.08000 0.01000 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.06000 0.02000 0.02600"/></geometry>
    </collision>
    <collision name="tibia_tip">
      <origin xyz="0.12400 0.00350 0.00000" rpy="0 0 0"/>
      <geometry><box size="0.02800 0.01300 0.01200"/></geometry>
    </collision>
    <collision name="foot">
      <origin xyz="0.14135 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.006"/></geometry>
    </collision>
  </link>
  <joint name="coxa_joint_6" type="revolute">
    <parent link="base_link"/>
    <child link="coxa_6"/>
    <origin xyz="0.06264500 -0.10850432 -0.014" rpy="0 0 5.235987755982989"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="3.464" velocity="7.686"/>
  </joint>
  <joint name="femur_joint_6" type="revolute">
    <parent link="coxa_6"/>
    <child link="femur_6"/>
    <origin xyz="0.05317 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.269" effort="5.194" velocity="5.289"/>
  </joint>
  <joint name="tibia_joint_6" type="revolute">
    <parent link="femur_6"/>
    <child link="tibia_6"/>
    <origin xyz="0.10188 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.269" effort="3.464" velocity="7.686"/>
  </joint>
</robot>
