<!-- The swinging spring with a floor, lights and cameras, for the viewer and offscreen renders.
     Open it with MuJoCo's viewer: see models/README.md. -->
<mujoco model="swinging_spring_scene">
  <include file="swinging_spring.xml"/>

  <statistic center="0 0 1.3" extent="1.6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="120" elevation="-15"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
             width="512" height="3072"/>
    <texture name="grid" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="key_light" pos="0 0 3.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="grid" contype="0" conaffinity="0"/>
    <!-- side: a level view of the whole spring, floor to pivot (pivot at 2 l, 1.33 l half
         height at 3.2 l distance); top: looking down the vertical onto the swing plane,
         through the translucent pivot mount -->
    <camera name="side" pos="0 -3.2 1.25" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <camera name="top" pos="0 0 4.2" xyaxes="1 0 0 0 1 0" fovy="30"/>
  </worldbody>
</mujoco>
