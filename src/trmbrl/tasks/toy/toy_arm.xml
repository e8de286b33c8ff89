<!-- Horizontal 2-DoF arm, 0.35 m + 0.30 m = 0.65 m (thesis §3.3.3, without the bowl).
     Joints rotate about vertical axes, so gravity does no work on them; velocity actuators
     track the commanded joint velocity that the acceleration commands integrate. -->
<mujoco model="toy_arm">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0.05" armature="0.005"/>
    <geom type="capsule" size="0.02" contype="0" conaffinity="0" rgba="0.55 0.6 0.75 1"/>
  </default>
  <worldbody>
    <light pos="0.3 0 1.5" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="1 1 0.1" rgba="0.9 0.9 0.9 1"/>
    <geom name="pedestal" type="cylinder" fromto="0 0 0 0 0 0.58" size="0.04" rgba="0.3 0.3 0.3 1"/>
    <body name="link1" pos="0 0 0.6">
      <joint name="shoulder"/>
      <geom name="link1" fromto="0 0 0 0.35 0 0" mass="0.8"/>
      <body name="link2" pos="0.35 0 0">
        <joint name="elbow"/>
        <geom name="link2" fromto="0 0 0 0.30 0 0" mass="0.5"/>
        <site name="ee" pos="0.30 0 0" size="0.012" rgba="0.9 0.2 0.2 1"/>
      </body>
    </body>
    <body name="reference" mocap="true" pos="0.45 0.2 0.6">
      <site name="reference" type="sphere" size="0.01" rgba="0.1 0.4 0.9 0.8"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="shoulder" joint="shoulder" kv="8" ctrllimited="true" ctrlrange="-3 3"/>
    <velocity name="elbow" joint="elbow" kv="5" ctrllimited="true" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
