<?xml version="1.0"?>
<!-- ABB IRB 4600-60/2.05 for tapom: public kinematic numbers (all joint frames parallel to
     the base at q = 0); collision = one capsule/sphere per link (approximate); inertials rough. -->
<robot name="abb_irb4600_60_205">
  <material name="abb_orange">
    <color rgba="1.0 0.43 0.0 1"/>
  </material>
  <material name="abb_grey">
    <color rgba="0.45 0.45 0.45 1"/>
  </material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.2475" rpy="0 0 0"/>
      <mass value="120"/>
      <inertia ixx="13.66425" ixy="0" ixz="0" iyy="13.66425" iyz="0" izz="10.584"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2475" rpy="0 0 0"/>
      <geometry>
        <capsule radius="0.42" length="0.495"/>
      </geometry>
      <material name="abb_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2475" rpy="0 0 0"/>
      <geometry>
        <capsule radius="0.42" length="0.495"/>
      </geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.0875 0 0" rpy="0 1.5707963267949 0"/>
      <mass value="110"/>
      <inertia ixx="6.6094325" ixy="0" ixz="0" iyy="6.6094325" iyz="0" izz="7.69318"/>
    </inertial>
    <visual>
      <origin xyz="0.0875 0 0" rpy="0 1.5707963267949 0"/>
      <geometry>
        <capsule radius="0.374" length="0.175"/>
      </geometry>
      <material name="abb_orange"/>
    </visual>
    <collision>
      <origin xyz="0.0875 0 0" rpy="0 1.5707963267949 0"/>
      <geometry>
        <capsule radius="0.374" length="0.175"/>
      </geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0 -0.184 0.45" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="5.95598" ixy="0" ixz="0" iyy="5.95598" iyz="0" izz="0.73947"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.184 0.45" rpy="0 0 0"/>
      <geometry>
        <capsule radius="0.157" length="0.9"/>
      </geometry>
      <material name="abb_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.184 0.45" rpy="0 0 0"/>
      <geometry>
        <capsule radius="0.157" length="0.9"/>
      </geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.075 0.05 0.0875" rpy="0 0.70862627212767 0"/>
      <mass value="70"/>
      <inertia ixx="3.6127970840808" ixy="0" ixz="0" iyy="3.6127970840808" iyz="0" izz="3.651515"/>
    </inertial>
    <visual>
      <origin xyz="0.075 0.05 0.0875" rpy="0 0.70862627212767 0"/>
      <geometry>
        <capsule radius="0.323" length="0.230488611432322"/>
      </geometry>
      <material name="abb_orange"/>
    </visual>
    <collision>
      <origin xyz="0.075 0.05 0.0875" rpy="0 0.70862627212767 0"/>
      <geometry>
        <capsule radius="0.323" length="0.230488611432322"/>
      </geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0.655 0 0" rpy="0 1.5707963267949 0"/>
      <mass value="25"/>
      <inertia ixx="1.294375" ixy="0" ixz="0" iyy="1.294375" iyz="0" izz="0.245"/>
    </inertial>
    <visual>
      <origin xyz="0.655 0 0" rpy="0 1.5707963267949 0"/>
      <geometry>
        <capsule radius="0.14" length="0.61"/>
      </geometry>
      <material name="abb_orange"/>
    </visual>
    <collision>
      <origin xyz="0.655 0 0" rpy="0 1.5707963267949 0"/>
      <geometry>
        <capsule radius="0.14" length="0.61"/>
      </geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0675 0 0" rpy="0 1.5707963267949 0"/>
      <mass value="8"/>
      <inertia ixx="0.0467166666666667" ixy="0" ixz="0" iyy="0.0467166666666667" iyz="0" izz="0.0289"/>
    </inertial>
    <visual>
      <origin xyz="0.0675 0 0" rpy="0 1.5707963267949 0"/>
      <geometry>
        <capsule radius="0.085" length="0.135"/>
      </geometry>
      <material name="abb_orange"/>
    </visual>
    <collision>
      <origin xyz="0.0675 0 0" rpy="0 1.5707963267949 0"/>
      <geometry>
        <capsule radius="0.085" length="0.135"/>
      </geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.003375" ixy="0" ixz="0" iyy="0.003375" iyz="0" izz="0.003375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
      <material name="abb_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
    </collision>
  </link>
  <link name="tool0"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.495" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141" upper="3.141" effort="4000" velocity="3.054"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.175 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="2.617" effort="4000" velocity="3.054"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.9" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141" upper="1.308" effort="2500" velocity="3.054"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.175" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.981" upper="6.981" effort="600" velocity="4.363"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.96 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.181" upper="2.094" effort="600" velocity="4.363"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.135 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.981" upper="6.981" effort="300" velocity="6.283"/>
  </joint>
  <joint name="joint_6-tool0" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267949 0"/>
  </joint>
</robot>
