<!-- Depth calibration: camera "down" 1 m above the floor, camera "above_box" 1 m above the floor
     over a box whose top is 0.2 m high. Both look straight down. -->
<mujoco model="depth_check">
  <compiler autolimits="true"/>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.6 0.6 0.6 1"/>
    <body name="box" pos="2 0 0.1">
      <geom name="box" type="box" size="0.4 0.4 0.1" rgba="0.2 0.5 0.8 1"/>
    </body>
    <camera name="down" pos="0 0 1" xyaxes="1 0 0 0 1 0" fovy="90"/>
    <camera name="above_box" pos="2 0 1" xyaxes="1 0 0 0 1 0" fovy="45"/>
  </worldbody>
</mujoco>
