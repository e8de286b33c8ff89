<!-- Rendering-only model of Pendulum-v1 (videos): a 1 m rod on a hinge, θ = 0 upright. -->
<mujoco model="pendulum_v1_render">
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".92 .92 .92" rgb2=".85 .85 .85"
             width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="4 4"/>
  </asset>
  <worldbody>
    <light pos="0 -3 4" dir="0 1 -1"/>
    <camera name="front" pos="0 -3.6 0" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <geom name="wall" type="plane" size="2 2 0.01" pos="0 0.1 0" zaxis="0 -1 0" material="grid"/>
    <body name="pivot" pos="0 0 0">
      <geom type="cylinder" size="0.05 0.05" zaxis="0 1 0" rgba=".2 .2 .2 1"/>
      <body name="rod">
        <joint name="theta" type="hinge" axis="0 -1 0"/>
        <geom name="rod" type="capsule" fromto="0 0 0 0 0 1" size="0.04" rgba=".8 .3 .3 1"/>
      </body>
    </body>
    <site name="upright" pos="0 0 1.08" size="0.03" rgba=".2 .7 .2 1"/>
  </worldbody>
</mujoco>
