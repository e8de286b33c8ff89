<!-- Mixing task (thesis §3.3.3): the toy task's horizontal 2-DoF arm (0.35 m + 0.30 m)
     with a 0.5 m stick hanging from its end effector into a bowl fixed beneath the
     reference circle. The bowl's walls and the particles are added by model.py (their
     sizes and count are options). Only the stick, the bowl and the particles collide. -->
<mujoco model="mixing">
  <compiler angle="radian"/>
  <option timestep="0.005" integrator="implicitfast"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0.05" armature="0.005"/>
    <geom type="capsule" size="0.02" contype="0" conaffinity="0" rgba="0.55 0.6 0.75 1"/>
  </default>
  <worldbody>
    <light pos="0.4 0.2 1.6" dir="0 0 -1" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 0" size="1 1 0.1" rgba="0.9 0.9 0.9 1"/>
    <geom name="pedestal" type="cylinder" fromto="0 0 0 0 0 0.58" size="0.04" rgba="0.3 0.3 0.3 1"/>
    <body name="link1" pos="0 0 0.6">
      <joint name="shoulder"/>
      <geom name="link1" fromto="0 0 0 0.35 0 0" mass="0.8"/>
      <body name="link2" pos="0.35 0 0">
        <joint name="elbow"/>
        <geom name="link2" fromto="0 0 0 0.30 0 0" mass="0.5"/>
        <site name="ee" pos="0.30 0 0" size="0.012" rgba="0.9 0.2 0.2 1"/>
        <!-- rigidly attached tool carrying the force sensor below -->
        <body name="stick" pos="0.30 0 0">
          <site name="stick_tip" pos="0 0 -0.5" size="0.008" rgba="0.9 0.2 0.2 1"/>
          <!-- capsule of radius 0.01 m whose total extent (caps included) is 0.5 m -->
          <geom name="stick" type="capsule" fromto="0 0 -0.01 0 0 -0.49" size="0.01" mass="0.1"
                contype="1" conaffinity="1" condim="3" rgba="0.2 0.35 0.85 1"/>
        </body>
      </body>
    </body>
    <camera name="side" pos="0.95 -0.55 1.05" xyaxes="0.6 0.8 0 -0.45 0.34 0.83"/>
    <camera name="top" pos="0.4 0.2 1.4" xyaxes="1 0 0 0 1 0"/>
    <body name="reference" mocap="true" pos="0.45 0.2 0.6">
      <site name="reference" type="sphere" size="0.01" rgba="0.1 0.4 0.9 0.8"/>
    </body>
  </worldbody>
  <actuator>
    <!-- torque limits of a small servo: the arm cannot crush particles through the bowl -->
    <velocity name="shoulder" joint="shoulder" kv="40" ctrllimited="true" ctrlrange="-3 3"
              forcelimited="true" forcerange="-8 8"/>
    <velocity name="elbow" joint="elbow" kv="30" ctrllimited="true" ctrlrange="-3 3"
              forcelimited="true" forcerange="-8 8"/>
  </actuator>
  <sensor>
    <!-- net contact force on the stick from the particles and the bowl (world frame, N) -->
    <contact name="stick_force" geom1="stick" num="1" reduce="netforce" data="force"/>
  </sensor>
</mujoco>
