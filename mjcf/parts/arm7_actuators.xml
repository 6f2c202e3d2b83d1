<!-- Position actuators for parts/arm7.xml, included into an <actuator> element. -->
<mujoco>
  <position name="shoulder_pan" joint="shoulder_pan_joint" kp="300" ctrlrange="-1.6056 1.6056"/>
  <position name="shoulder_lift" joint="shoulder_lift_joint" kp="600" ctrlrange="-1.221 1.518"/>
  <position name="upperarm_roll" joint="upperarm_roll_joint" kp="300" ctrlrange="-3.14159 3.14159"/>
  <position name="elbow_flex" joint="elbow_flex_joint" kp="300" ctrlrange="-2.251 2.251"/>
  <position name="forearm_roll" joint="forearm_roll_joint" kp="100" ctrlrange="-3.14159 3.14159"/>
  <position name="wrist_flex" joint="wrist_flex_joint" kp="100" ctrlrange="-2.16 2.16"/>
  <position name="wrist_roll" joint="wrist_roll_joint" kp="50" ctrlrange="-3.14159 3.14159"/>
</mujoco>
