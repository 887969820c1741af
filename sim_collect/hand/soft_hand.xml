<mujoco model="soft_suction_hand">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default>
    <default class="hand">
      <default class="link">
        <geom type="box" rgba="0.92 0.92 0.88 1" friction="0.1 0.005 0.0001" density="1100"
              solref="0.004 1" priority="0" group="2"/>
      </default>
      <default class="pad">
        <geom type="box" rgba="0.2 0.45 0.85 1" friction="0.1 0.005 0.0001" density="1100"
              solref="0.006 1" solimp="0.9 0.97 0.002" group="2"/>
        <default class="tip_pad">
          <geom solref="0.004 1" solimp="0.95 0.99 0.0005" solmix="100" condim="4"/>
        </default>
      </default>
      <default class="touch">
        <site type="box" rgba="1 0.3 0.2 0.25" group="4"/>
      </default>
    </default>
  </default>
  <asset>
    <mesh name="left_tip_link" vertex="-0.00600 -0.01500 0.00000 0.00600 -0.01500 0.00000 0.00600 -0.01500 -0.03000 -0.00600 -0.01500 -0.02500 -0.00600 0.01500 0.00000 0.00600 0.01500 0.00000 0.00600 0.01500 -0.03000 -0.00600 0.01500 -0.02500"/>
    <mesh name="right_tip_link" vertex="0.00600 -0.01500 0.00000 -0.00600 -0.01500 0.00000 -0.00600 -0.01500 -0.03000 0.00600 -0.01500 -0.02500 0.00600 0.01500 0.00000 -0.00600 0.01500 0.00000 -0.00600 0.01500 -0.03000 0.00600 0.01500 -0.02500"/>
  </asset>
  <worldbody>
    <light pos="0 -0.4 1.0" dir="0 0.4 -1"/>
    <body name="hand_base" pos="0.0 0.0 0.4" gravcomp="1">
      <joint name="wrist_x" type="slide" axis="1 0 0" damping="5"/>
      <joint name="wrist_y" type="slide" axis="0 1 0" damping="5"/>
      <joint name="wrist_z" type="slide" axis="0 0 1" damping="5"/>
      <joint name="wrist_yaw" axis="0 0 1" damping="0.5"/>
      <body name="hand" xyaxes="1 0 0 0 1 0" gravcomp="1">
      <geom name="palm" class="link" size="0.0320 0.0200 0.01" pos="0 0 0.01"
            rgba="0.25 0.27 0.3 1" mass="0.3"/>
      <site name="palm_center" pos="0 0 0" size="0.004" rgba="1 0 0 1"/>
      <body name="motor_rotor" pos="0 0 0.03" gravcomp="1">
        <joint name="motor" axis="0 1 0" range="0 180" armature="0.002" damping="0.05"/>
        <geom name="rotor" type="cylinder" size="0.012 0.01" euler="90 0 0" contype="0" conaffinity="0"
              mass="0.02" rgba="0.8 0.6 0.1 1" group="2"/>
      </body>
      <body name="left_proximal" pos="-0.0200 0 0" euler="0 25.0 0" gravcomp="1">
        <joint name="left_j1" axis="0 -1 0" stiffness="0.05" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="left_proximal_link" class="link" size="0.006 0.015 0.0160" pos="0 0 -0.0160"/>
        <geom name="left_proximal_pad" class="pad" size="0.0015 0.013 0.01"
              pos="0.0075 0 -0.0160"/>
        <site name="left_proximal_touch" class="touch" size="0.004 0.015 0.0115"
              pos="0.0085 0 -0.0160"/>
      <body name="left_middle" pos="0 0 -0.0320" gravcomp="1">
        <joint name="left_j2" axis="0 -1 0" stiffness="0.1" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="left_middle_link" class="link" size="0.006 0.015 0.0160" pos="0 0 -0.0160"/>
        <geom name="left_middle_pad" class="pad" size="0.0015 0.013 0.01"
              pos="0.0075 0 -0.0160"/>
        <site name="left_middle_touch" class="touch" size="0.004 0.015 0.0115"
              pos="0.0085 0 -0.0160"/>
      <body name="left_distal" pos="0 0 -0.0320" gravcomp="1">
        <joint name="left_j3" axis="0 -1 0" stiffness="0.3" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="left_distal_link" class="link" size="0.006 0.015 0.0160" pos="0 0 -0.0160"/>
        <geom name="left_distal_pad" class="pad" size="0.0015 0.013 0.01"
              pos="0.0075 0 -0.0160"/>
        <site name="left_distal_touch" class="touch" size="0.004 0.015 0.0115"
              pos="0.0085 0 -0.0160"/>
      <body name="left_tip" pos="0 0 -0.0320" gravcomp="1">
        <joint name="left_j4" axis="0 -1 0" stiffness="0.6" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="left_tip_link" class="link" type="mesh" mesh="left_tip_link"/>
        <geom name="left_tip_pad" class="tip_pad" size="0.00342 0.013 0.01"
              pos="0.00700 0 -0.02162" euler="0 8.0 0"/>
        <site name="left_tip_touch" class="touch" size="0.004 0.015 0.014"
              pos="0.00990 0 -0.02203" euler="0 8.0 0"/>
      </body>
      </body>
      </body>
      </body>
      <body name="right_proximal" pos="0.0200 0 0" euler="0 -25.0 0" gravcomp="1">
        <joint name="right_j1" axis="0 1 0" stiffness="0.05" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="right_proximal_link" class="link" size="0.006 0.015 0.0160" pos="0 0 -0.0160"/>
        <geom name="right_proximal_pad" class="pad" size="0.0015 0.013 0.01"
              pos="-0.0075 0 -0.0160"/>
        <site name="right_proximal_touch" class="touch" size="0.004 0.015 0.0115"
              pos="-0.0085 0 -0.0160"/>
      <body name="right_middle" pos="0 0 -0.0320" gravcomp="1">
        <joint name="right_j2" axis="0 1 0" stiffness="0.1" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="right_middle_link" class="link" size="0.006 0.015 0.0160" pos="0 0 -0.0160"/>
        <geom name="right_middle_pad" class="pad" size="0.0015 0.013 0.01"
              pos="-0.0075 0 -0.0160"/>
        <site name="right_middle_touch" class="touch" size="0.004 0.015 0.0115"
              pos="-0.0085 0 -0.0160"/>
      <body name="right_distal" pos="0 0 -0.0320" gravcomp="1">
        <joint name="right_j3" axis="0 1 0" stiffness="0.3" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="right_distal_link" class="link" size="0.006 0.015 0.0160" pos="0 0 -0.0160"/>
        <geom name="right_distal_pad" class="pad" size="0.0015 0.013 0.01"
              pos="-0.0075 0 -0.0160"/>
        <site name="right_distal_touch" class="touch" size="0.004 0.015 0.0115"
              pos="-0.0085 0 -0.0160"/>
      <body name="right_tip" pos="0 0 -0.0320" gravcomp="1">
        <joint name="right_j4" axis="0 1 0" stiffness="0.6" damping="0.01"
               range="0.0 100.0" armature="0.0002"/>
        <geom name="right_tip_link" class="link" type="mesh" mesh="right_tip_link"/>
        <geom name="right_tip_pad" class="tip_pad" size="0.00342 0.013 0.01"
              pos="-0.00700 0 -0.02162" euler="0 -8.0 0"/>
        <site name="right_tip_touch" class="touch" size="0.004 0.015 0.014"
              pos="-0.00990 0 -0.02203" euler="0 -8.0 0"/>
      </body>
      </body>
      </body>
      </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="left_tendon" stiffness="0.6" springlength="0">
      <joint joint="left_j1" coef="1"/>
      <joint joint="left_j2" coef="1"/>
      <joint joint="left_j3" coef="1"/>
      <joint joint="left_j4" coef="1"/>
      <joint joint="motor" coef="-0.7"/>
    </fixed>
    <fixed name="right_tendon" stiffness="0.6" springlength="0">
      <joint joint="right_j1" coef="1"/>
      <joint joint="right_j2" coef="1"/>
      <joint joint="right_j3" coef="1"/>
      <joint joint="right_j4" coef="1"/>
      <joint joint="motor" coef="-0.7"/>
    </fixed>
  </tendon>

  <actuator>
    <position name="wrist_x" joint="wrist_x" kp="3000" kv="120" ctrlrange="-1 1"/>
    <position name="wrist_y" joint="wrist_y" kp="3000" kv="120" ctrlrange="-1 1"/>
    <position name="wrist_z" joint="wrist_z" kp="3000" kv="120" ctrlrange="-1 1"/>
    <position name="wrist_yaw" joint="wrist_yaw" kp="50" kv="3" ctrlrange="-3.1416 3.1416"/>
    <position name="motor" joint="motor" kp="200" kv="2" ctrlrange="0 3.1416"/>
  </actuator>

  <sensor>
    <touch name="touch_left_proximal" site="left_proximal_touch"/>
    <touch name="touch_left_middle" site="left_middle_touch"/>
    <touch name="touch_left_distal" site="left_distal_touch"/>
    <touch name="touch_left_tip" site="left_tip_touch"/>
    <touch name="touch_right_proximal" site="right_proximal_touch"/>
    <touch name="touch_right_middle" site="right_middle_touch"/>
    <touch name="touch_right_distal" site="right_distal_touch"/>
    <touch name="touch_right_tip" site="right_tip_touch"/>
    <jointpos name="motor_angle" joint="motor"/>
    <contact name="contact_left_proximal" geom1="left_proximal_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_left_middle" geom1="left_middle_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_left_distal" geom1="left_distal_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_left_tip" geom1="left_tip_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_right_proximal" geom1="right_proximal_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_right_middle" geom1="right_middle_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_right_distal" geom1="right_distal_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_right_tip" geom1="right_tip_pad" subtree2="hand_base" num="1" data="found force pos" reduce="netforce"/>
    <contact name="contact_left_finger" subtree1="left_proximal" subtree2="hand_base" num="1" data="found force" reduce="netforce"/>
    <contact name="contact_right_finger" subtree1="right_proximal" subtree2="hand_base" num="1" data="found force" reduce="netforce"/>
  </sensor>
</mujoco>
