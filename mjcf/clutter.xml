<!-- The cluttered benchmark scene: a 7-DoF arm among three tables with 30 free objects
     (boxes and cylinders of YCB sizes) resting on them. Physics at 120 Hz as in the paper. -->
<mujoco model="clutter">
  <compiler autolimits="true" angle="radian"/>
  <option timestep="0.008333333" cone="elliptic"/>
  <visual><map znear="0.01"/></visual>
  <default>
    <geom friction="1 0.005 0.0001" solref="0.01 1"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" castshadow="true"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.75 0.72 0.68 1"/>
    <camera name="overview" pos="-1.6 -1.6 2.2" xyaxes="0.707 -0.707 0 0.45 0.45 0.77" fovy="60"/>
    <camera name="head_depth" pos="0.17 0 1.2" xyaxes="0 -1 0 0.55 0 0.835" fovy="90"/>
    <include file="parts/arm7.xml"/>
    <body name="table0" pos="1.900 0.000 0">
      <geom name="table0_top" type="box" pos="0 0 0.72" size="0.4 0.4 0.02" rgba="0.55 0.4 0.25 1"/>
      <geom type="box" pos="-0.36 -0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="-0.36 0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="0.36 -0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="0.36 0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
    </body>
    <body name="object0" pos="1.630 -0.200 0.7610">
      <freejoint/>
      <geom type="box" size="0.03 0.045 0.02" mass="0.2" rgba="0.96 0.48 0.12 1"/>
    </body>
    <body name="object1" pos="1.810 -0.200 0.7860">
      <freejoint/>
      <geom type="cylinder" size="0.033 0.045" mass="0.3" rgba="0.37 0.61 0.55 1"/>
    </body>
    <body name="object2" pos="1.990 -0.200 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.33 0.50 0.13 1"/>
    </body>
    <body name="object3" pos="2.170 -0.200 0.7910">
      <freejoint/>
      <geom type="cylinder" size="0.035 0.05" mass="0.3" rgba="0.69 0.24 0.38 1"/>
    </body>
    <body name="object4" pos="1.630 0.000 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.74 0.61 0.13 1"/>
    </body>
    <body name="object5" pos="1.810 0.000 0.7860">
      <freejoint/>
      <geom type="cylinder" size="0.033 0.045" mass="0.3" rgba="0.58 0.88 0.12 1"/>
    </body>
    <body name="object6" pos="1.990 0.000 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.50 0.30 0.16 1"/>
    </body>
    <body name="object7" pos="2.170 0.000 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.69 0.68 0.15 1"/>
    </body>
    <body name="object8" pos="1.630 0.200 0.7810">
      <freejoint/>
      <geom type="box" size="0.045 0.03 0.04" mass="0.2" rgba="0.75 0.46 0.37 1"/>
    </body>
    <body name="object9" pos="1.810 0.200 0.7910">
      <freejoint/>
      <geom type="cylinder" size="0.035 0.05" mass="0.3" rgba="0.70 0.63 0.35 1"/>
    </body>
    <body name="table1" pos="0.200 1.200 0">
      <geom name="table1_top" type="box" pos="0 0 0.72" size="0.4 0.4 0.02" rgba="0.55 0.4 0.25 1"/>
      <geom type="box" pos="-0.36 -0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="-0.36 0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="0.36 -0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="0.36 0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
    </body>
    <body name="object10" pos="-0.070 1.000 0.7810">
      <freejoint/>
      <geom type="box" size="0.045 0.03 0.04" mass="0.2" rgba="0.60 0.42 0.39 1"/>
    </body>
    <body name="object11" pos="0.110 1.000 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.55 0.37 0.19 1"/>
    </body>
    <body name="object12" pos="0.290 1.000 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.36 0.41 0.35 1"/>
    </body>
    <body name="object13" pos="0.470 1.000 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.81 0.40 0.59 1"/>
    </body>
    <body name="object14" pos="-0.070 1.200 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.66 0.32 0.27 1"/>
    </body>
    <body name="object15" pos="0.110 1.200 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.60 0.87 0.14 1"/>
    </body>
    <body name="object16" pos="0.290 1.200 0.7810">
      <freejoint/>
      <geom type="box" size="0.045 0.03 0.04" mass="0.2" rgba="0.70 0.81 0.26 1"/>
    </body>
    <body name="object17" pos="0.470 1.200 0.7860">
      <freejoint/>
      <geom type="cylinder" size="0.033 0.045" mass="0.3" rgba="0.55 0.55 0.50 1"/>
    </body>
    <body name="object18" pos="-0.070 1.400 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.89 0.86 0.34 1"/>
    </body>
    <body name="object19" pos="0.110 1.400 0.7860">
      <freejoint/>
      <geom type="cylinder" size="0.033 0.045" mass="0.3" rgba="0.35 0.71 0.25 1"/>
    </body>
    <body name="table2" pos="0.200 -1.200 0">
      <geom name="table2_top" type="box" pos="0 0 0.72" size="0.4 0.4 0.02" rgba="0.55 0.4 0.25 1"/>
      <geom type="box" pos="-0.36 -0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="-0.36 0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="0.36 -0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
      <geom type="box" pos="0.36 0.36 0.350" size="0.025 0.025 0.350" rgba="0.45 0.32 0.2 1"/>
    </body>
    <body name="object20" pos="-0.070 -1.400 0.7810">
      <freejoint/>
      <geom type="box" size="0.045 0.03 0.04" mass="0.2" rgba="1.00 0.78 0.24 1"/>
    </body>
    <body name="object21" pos="0.110 -1.400 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.92 0.44 0.57 1"/>
    </body>
    <body name="object22" pos="0.290 -1.400 0.7610">
      <freejoint/>
      <geom type="box" size="0.03 0.045 0.02" mass="0.2" rgba="0.42 0.28 0.13 1"/>
    </body>
    <body name="object23" pos="0.470 -1.400 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.39 0.37 0.30 1"/>
    </body>
    <body name="object24" pos="-0.070 -1.200 0.7610">
      <freejoint/>
      <geom type="box" size="0.03 0.045 0.02" mass="0.2" rgba="0.36 0.51 0.37 1"/>
    </body>
    <body name="object25" pos="0.110 -1.200 0.7910">
      <freejoint/>
      <geom type="cylinder" size="0.035 0.05" mass="0.3" rgba="0.87 0.80 0.24 1"/>
    </body>
    <body name="object26" pos="0.290 -1.200 0.7610">
      <freejoint/>
      <geom type="box" size="0.03 0.045 0.02" mass="0.2" rgba="0.99 0.68 0.29 1"/>
    </body>
    <body name="object27" pos="0.470 -1.200 0.7910">
      <freejoint/>
      <geom type="cylinder" size="0.035 0.05" mass="0.3" rgba="0.41 0.32 0.22 1"/>
    </body>
    <body name="object28" pos="-0.070 -1.000 0.7910">
      <freejoint/>
      <geom type="box" size="0.035 0.035 0.05" mass="0.2" rgba="0.31 0.78 0.19 1"/>
    </body>
    <body name="object29" pos="0.110 -1.000 0.7710">
      <freejoint/>
      <geom type="cylinder" size="0.04 0.03" mass="0.3" rgba="0.30 0.49 0.28 1"/>
    </body>
  </worldbody>
  <actuator>
    <include file="parts/arm7_actuators.xml"/>
  </actuator>
</mujoco>
