<!-- Scooping task (thesis §3.3.4): a 4-DoF arm (base yaw + three pitch joints), gravity-
     compensated and velocity-servoed, with a bowl-shaped spoon and a wrist force/torque
     sensor. Dimensions must match kinematics.py (a test compares the two). The containers
     and the particles are added by model.py. Arm links and spoon collide with the
     containers, the table and the particles, but not with each other. -->
<mujoco model="scooping">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="implicitfast"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>
  <default>
    <joint type="hinge" axis="0 -1 0" damping="0.02" armature="0.01"/>
    <geom contype="2" conaffinity="1" condim="3" friction="0.5 0.005 0.0001"
          rgba="0.55 0.6 0.75 1"/>
    <default class="spoon">
      <geom type="box" mass="0.006" rgba="0.85 0.85 0.9 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 1.2" dir="0 0 -1" castshadow="false"/>
    <light pos="0.6 -0.6 0.9" dir="-0.5 0.5 -0.7" castshadow="false" diffuse="0.4 0.4 0.4"/>
    <!-- rolling friction (condim 6): a straw cut that lands on the table stays near where it
         lands; a frictionless-rolling sphere would roll on for metres -->
    <geom name="table" type="plane" size="0.8 0.8 0.1" contype="1" conaffinity="1"
          condim="6" friction="0.5 0.005 0.005" rgba="0.92 0.92 0.92 1"/>
    <geom name="pedestal" type="cylinder" fromto="0 0 0 0 0 0.12" size="0.035"
          contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
    <body name="turret" pos="0 0 0.14" gravcomp="1">
      <joint name="yaw" axis="0 0 1"/>
      <geom name="turret" type="cylinder" size="0.03 0.02" contype="0" conaffinity="0"
            mass="0.2" rgba="0.3 0.3 0.35 1"/>
      <body name="upper_arm" gravcomp="1">
        <joint name="shoulder"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0 0.22 0 0" size="0.015" mass="0.15"/>
        <body name="forearm" pos="0.22 0 0" gravcomp="1">
          <joint name="elbow"/>
          <geom name="forearm" type="capsule" fromto="0 0 0 0.20 0 0" size="0.012" mass="0.12"/>
          <body name="spoon" pos="0.20 0 0" gravcomp="1">
            <joint name="wrist"/>
            <!-- the F/T sensor measures what the forearm exerts on the spoon at the wrist -->
            <site name="wrist_ft" size="0.008" rgba="0.9 0.2 0.2 1"/>
            <geom name="handle" type="capsule" fromto="0 0 0 0.036 0 -0.068" size="0.005"
                  mass="0.01" rgba="0.85 0.85 0.9 1"/>
            <!-- bowl: floor 6 x 5 cm whose top centre is the tool point (0.07, 0, -0.08);
                 1.5 cm side and back walls, open at the nose so that it scoops and pours -->
            <geom name="spoon_floor" class="spoon" pos="0.07 0 -0.083" size="0.03 0.025 0.003"/>
            <geom name="spoon_left" class="spoon" pos="0.07 0.027 -0.0755" size="0.03 0.002 0.0105"/>
            <geom name="spoon_right" class="spoon" pos="0.07 -0.027 -0.0755" size="0.03 0.002 0.0105"/>
            <geom name="spoon_back" class="spoon" pos="0.038 0 -0.0755" size="0.002 0.029 0.0105"/>
            <site name="tool" pos="0.07 0 -0.08" size="0.006" rgba="0.1 0.4 0.9 1"/>
          </body>
        </body>
      </body>
    </body>
    <camera name="front" pos="0.95 0 0.55" xyaxes="0 1 0 -0.45 0 0.89"/>
    <camera name="side" pos="0.75 -0.75 0.6" xyaxes="0.71 0.71 0 -0.33 0.33 0.88"/>
    <camera name="top" pos="0.22 0 0.8" xyaxes="0 -1 0 1 0 0"/>
    <body name="reference" mocap="true" pos="0.22 0 0.16">
      <site name="reference" type="sphere" size="0.008" rgba="0.1 0.8 0.2 0.8"/>
    </body>
  </worldbody>
  <actuator>
    <!-- velocity servos with the stall torques of small hobby servos (Dynamixel class) -->
    <velocity name="yaw" joint="yaw" kv="5" ctrlrange="-3 3" forcerange="-4 4"/>
    <velocity name="shoulder" joint="shoulder" kv="5" ctrlrange="-3 3" forcerange="-4 4"/>
    <velocity name="elbow" joint="elbow" kv="4" ctrlrange="-3 3" forcerange="-4 4"/>
    <velocity name="wrist" joint="wrist" kv="1" ctrlrange="-3 3" forcerange="-1.5 1.5"/>
  </actuator>
  <sensor>
    <force name="wrist_force" site="wrist_ft"/>
    <torque name="wrist_torque" site="wrist_ft"/>
  </sensor>
</mujoco>
