<!-- The small benchmark scene: a 7-DoF arm and one free box on the floor (nq 14, nv 13). -->
<mujoco model="arm">
  <compiler autolimits="true" angle="radian"/>
  <option timestep="0.008333333"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.7 0.7 0.7 1"/>
    <include file="parts/arm7.xml"/>
    <body name="box" pos="0.7 0 0.05">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05" mass="0.3" rgba="0.9 0.3 0.2 1"/>
    </body>
  </worldbody>
  <actuator>
    <include file="parts/arm7_actuators.xml"/>
  </actuator>
</mujoco>
