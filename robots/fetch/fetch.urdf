<?xml version="1.0"?>
<!-- The Fetch mobile manipulator for m3: joint origins, axes, limits and link masses from
     fetch_description (fetch_ros 0.8.3); each link's collision and visual geometry is one box or
     cylinder fitted to the extents of its collision mesh, so that physics and depth stay fast.
     Inertias are those of the fitted primitives. The bellows and e-stop are left out. -->
<robot name="fetch">
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="light"><color rgba="0.85 0.85 0.88 1"/></material>
  <material name="blue"><color rgba="0.12 0.3 0.65 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="-0.0036 0 0.0014" rpy="0 0 0"/><mass value="70.1294"/><inertia ixx="1.90051" ixy="0" ixz="0" iyy="1.90051" iyz="0" izz="2.74907"/></inertial>
    <visual><origin xyz="0 0 0.21" rpy="0 0 0"/><geometry><cylinder radius="0.28" length="0.3"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.21" rpy="0 0 0"/><geometry><cylinder radius="0.28" length="0.3"/></geometry></collision>
  </link>
  <link name="r_wheel_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="4.3542"/><inertia ixx="0.00465355" ixy="0" ixz="0" iyy="0.00783756" iyz="0" izz="0.00465355"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.045"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.045"/></geometry></collision>
  </link>
  <link name="l_wheel_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="4.3542"/><inertia ixx="0.00465355" ixy="0" ixz="0" iyy="0.00783756" iyz="0" izz="0.00465355"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.045"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.045"/></geometry></collision>
  </link>
  <link name="torso_lift_link">
    <inertial><origin xyz="-0.0013 -0.0009 0.2935" rpy="0 0 0"/><mass value="10.7796"/><inertia ixx="0.402069" ixy="0" ixz="0" iyy="0.411488" iyz="0" izz="0.219556"/></inertial>
    <visual><origin xyz="-0.0065 0 0.3155" rpy="0 0 0"/><geometry><box size="0.357 0.342 0.575"/></geometry><material name="light"/></visual>
    <collision><origin xyz="-0.0065 0 0.3155" rpy="0 0 0"/><geometry><box size="0.357 0.342 0.575"/></geometry></collision>
  </link>
  <link name="head_pan_link">
    <inertial><origin xyz="0.0321 0.0161 0.039" rpy="0 0 0"/><mass value="2.2556"/><inertia ixx="0.0179042" ixy="0" ixz="0" iyy="0.0220184" iyz="0" izz="0.0348641"/></inertial>
    <visual><origin xyz="0.036 0 0.055" rpy="0 0 0"/><geometry><box size="0.322 0.286 0.116"/></geometry><material name="light"/></visual>
    <collision><origin xyz="0.036 0 0.055" rpy="0 0 0"/><geometry><box size="0.322 0.286 0.116"/></geometry></collision>
  </link>
  <link name="head_tilt_link">
    <inertial><origin xyz="0.0081 0.0025 0.0113" rpy="0 0 0"/><mass value="0.9087"/><inertia ixx="0.00425574" ixy="0" ixz="0" iyy="0.00183254" iyz="0" izz="0.00425574"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.11 0.21 0.11"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.11 0.21 0.11"/></geometry></collision>
  </link>
  <link name="shoulder_pan_link">
    <inertial><origin xyz="0.0927 -0.0056 0.0564" rpy="0 0 0"/><mass value="2.5587"/><inertia ixx="0.00945717" ixy="0" ixz="0" iyy="0.0171998" iyz="0" izz="0.0146208"/></inertial>
    <visual><origin xyz="0.0625 -0.0115 0.036" rpy="0 0 0"/><geometry><box size="0.229 0.127 0.168"/></geometry><material name="light"/></visual>
    <collision><origin xyz="0.0625 -0.0115 0.036" rpy="0 0 0"/><geometry><box size="0.229 0.127 0.168"/></geometry></collision>
  </link>
  <link name="shoulder_lift_link">
    <inertial><origin xyz="0.1432 0.0072 -0.0001" rpy="0 0 0"/><mass value="2.6615"/><inertia ixx="0.00654929" ixy="0" ixz="0" iyy="0.0151315" iyz="0" izz="0.0152932"/></inertial>
    <visual><origin xyz="0.056 0.0095 0" rpy="0 0 0"/><geometry><box size="0.232 0.123 0.12"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0.056 0.0095 0" rpy="0 0 0"/><geometry><box size="0.232 0.123 0.12"/></geometry></collision>
  </link>
  <link name="upperarm_roll_link">
    <inertial><origin xyz="0.1165 0.0014 0" rpy="0 0 0"/><mass value="2.3311"/><inertia ixx="0.00504003" ixy="0" ixz="0" iyy="0.0126472" iyz="0" izz="0.013485"/></inertial>
    <visual><origin xyz="0.0685 -0.0095 0" rpy="0 0 0"/><geometry><box size="0.233 0.123 0.104"/></geometry><material name="light"/></visual>
    <collision><origin xyz="0.0685 -0.0095 0" rpy="0 0 0"/><geometry><box size="0.233 0.123 0.104"/></geometry></collision>
  </link>
  <link name="elbow_flex_link">
    <inertial><origin xyz="0.1279 0.0073 0" rpy="0 0 0"/><mass value="2.1299"/><inertia ixx="0.00460502" ixy="0" ixz="0" iyy="0.0103549" iyz="0" izz="0.0111204"/></inertial>
    <visual><origin xyz="0.057 0.0095 0" rpy="0 0 0"/><geometry><box size="0.218 0.123 0.104"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0.057 0.0095 0" rpy="0 0 0"/><geometry><box size="0.218 0.123 0.104"/></geometry></collision>
  </link>
  <link name="forearm_roll_link">
    <inertial><origin xyz="0.1097 -0.0266 0" rpy="0 0 0"/><mass value="1.6563"/><inertia ixx="0.00415966" ixy="0" ixz="0" iyy="0.00746439" iyz="0" izz="0.00863829"/></inertial>
    <visual><origin xyz="0.072 -0.0175 0" rpy="0 0 0"/><geometry><box size="0.208 0.139 0.104"/></geometry><material name="light"/></visual>
    <collision><origin xyz="0.072 -0.0175 0" rpy="0 0 0"/><geometry><box size="0.208 0.139 0.104"/></geometry></collision>
  </link>
  <link name="wrist_flex_link">
    <inertial><origin xyz="0.0882 0.0009 -0.0001" rpy="0 0 0"/><mass value="1.725"/><inertia ixx="0.00365944" ixy="0" ixz="0" iyy="0.005612" iyz="0" izz="0.00616184"/></inertial>
    <visual><origin xyz="0.032 0.0065 0" rpy="0 0 0"/><geometry><box size="0.168 0.121 0.104"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0.032 0.0065 0" rpy="0 0 0"/><geometry><box size="0.168 0.121 0.104"/></geometry></collision>
  </link>
  <link name="wrist_roll_link">
    <inertial><origin xyz="0.0095 0.0004 -0.0002" rpy="0 0 0"/><mass value="0.1354"/><inertia ixx="0.000244081" ixy="0" ixz="0" iyy="0.000142903" iyz="0" izz="0.000142903"/></inertial>
    <visual><origin xyz="-0.0015 0 0" rpy="0 0 0"/><geometry><box size="0.043 0.104 0.104"/></geometry><material name="light"/></visual>
    <collision><origin xyz="-0.0015 0 0" rpy="0 0 0"/><geometry><box size="0.043 0.104 0.104"/></geometry></collision>
  </link>
  <link name="gripper_link">
    <inertial><origin xyz="-0.09 -0.0001 -0.0017" rpy="0 0 0"/><mass value="1.5175"/><inertia ixx="0.00281699" ixy="0" ixz="0" iyy="0.00269154" iyz="0" izz="0.00388986"/></inertial>
    <visual><origin xyz="-0.093 0 0" rpy="0 0 0"/><geometry><box size="0.122 0.126 0.08"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="-0.093 0 0" rpy="0 0 0"/><geometry><box size="0.122 0.126 0.08"/></geometry></collision>
  </link>
  <link name="r_gripper_finger_link">
    <inertial><origin xyz="-0.01 0 0" rpy="0 0 0"/><mass value="0.0798"/><inertia ixx="5.99165e-06" ixy="0" ixz="0" iyy="2.84354e-05" iyz="0" izz="2.54362e-05"/></inertial>
    <visual><origin xyz="0.001 -0.0085 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.026"/></geometry><material name="light"/></visual>
    <collision><origin xyz="0.001 -0.0085 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.026"/></geometry></collision>
  </link>
  <link name="l_gripper_finger_link">
    <inertial><origin xyz="-0.01 0 0" rpy="0 0 0"/><mass value="0.0798"/><inertia ixx="5.99165e-06" ixy="0" ixz="0" iyy="2.84354e-05" iyz="0" izz="2.54362e-05"/></inertial>
    <visual><origin xyz="0.001 0.0085 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.026"/></geometry><material name="light"/></visual>
    <collision><origin xyz="0.001 0.0085 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.026"/></geometry></collision>
  </link>
  <link name="laser_link">
    <inertial><origin xyz="-0.030623 0.000709 0.055197" rpy="0 0 0"/><mass value="0.00833"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="r_wheel_link"/><origin xyz="0.0012914 -0.18738 0.055325" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="l_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="l_wheel_link"/><origin xyz="0.0012914 0.18738 0.055325" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/><child link="torso_lift_link"/><origin xyz="-0.086875 0 0.37743" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.38615" effort="450" velocity="0.1"/>
  </joint>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/><child link="head_pan_link"/><origin xyz="0.053125 0 0.603001" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="0.32" velocity="1.57"/>
  </joint>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/><child link="head_tilt_link"/><origin xyz="0.14253 0 0.057999" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.76" upper="1.45" effort="0.68" velocity="1.57"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/><child link="shoulder_pan_link"/><origin xyz="0.119525 0 0.34858" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6056" upper="1.6056" effort="33.82" velocity="1.256"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_pan_link"/><child link="shoulder_lift_link"/><origin xyz="0.117 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.221" upper="1.518" effort="131.76" velocity="1.454"/>
  </joint>
  <joint name="upperarm_roll_joint" type="continuous">
    <parent link="shoulder_lift_link"/><child link="upperarm_roll_link"/><origin xyz="0.219 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0" effort="76.94" velocity="1.571"/>
  </joint>
  <joint name="elbow_flex_joint" type="revolute">
    <parent link="upperarm_roll_link"/><child link="elbow_flex_link"/><origin xyz="0.133 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.251" upper="2.251" effort="66.18" velocity="1.521"/>
  </joint>
  <joint name="forearm_roll_joint" type="continuous">
    <parent link="elbow_flex_link"/><child link="forearm_roll_link"/><origin xyz="0.197 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0" effort="29.35" velocity="1.571"/>
  </joint>
  <joint name="wrist_flex_joint" type="revolute">
    <parent link="forearm_roll_link"/><child link="wrist_flex_link"/><origin xyz="0.1245 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.16" upper="2.16" effort="25.7" velocity="2.268"/>
  </joint>
  <joint name="wrist_roll_joint" type="continuous">
    <parent link="wrist_flex_link"/><child link="wrist_roll_link"/><origin xyz="0.1385 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0" effort="7.36" velocity="2.268"/>
  </joint>
  <joint name="gripper_axis" type="fixed">
    <parent link="wrist_roll_link"/><child link="gripper_link"/><origin xyz="0.16645 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="r_gripper_finger_joint" type="prismatic">
    <parent link="gripper_link"/><child link="r_gripper_finger_link"/><origin xyz="0 0.015425 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.05" effort="60" velocity="0.05"/>
  </joint>
  <joint name="l_gripper_finger_joint" type="prismatic">
    <parent link="gripper_link"/><child link="l_gripper_finger_link"/><origin xyz="0 -0.015425 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" effort="60" velocity="0.05"/>
  </joint>
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/><child link="laser_link"/><origin xyz="0.235 0 0.2878" rpy="3.14159 0 0"/>
  </joint>
</robot>
