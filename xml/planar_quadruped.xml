<!-- Planar 11-DoF quadruped of Zhang et al., "How does the structure embedded in learning
     policy affect learning quadruped locomotion?" (docs/MODEL.md).
     Joint convention: hinge axes are (0, -1, 0) so that a positive hip or knee angle swings the
     foot forward (+x) and a positive pitch lifts the nose. Hip angle: thigh from the downward
     vertical; knee angle: shank relative to thigh. Legs in the order FL, FR, BL, BR; left and right
     legs coincide in the plane and never collide with each other: the only contacts are the explicit
     floor pairs. Joint armature, joint-limit and contact softness and friction are the authors'. -->
<mujoco model="planar_quadruped">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" solver="Newton" iterations="4" ls_iterations="8"
          jacobian="dense"/>

  <default>
    <!-- density chosen so that the 9 capsules weigh 14 kg in all (torso 5.85 kg, segments 1.02 kg) -->
    <geom contype="0" conaffinity="0" density="1116.3" rgba="0.75 0.6 0.4 1"/>
    <default class="leg">
      <geom type="capsule" size="0.03" rgba="0.3 0.4 0.6 1"/>
    </default>
    <!-- the foot is the shank's end cap; this massless sphere of the shank's radius only marks it
         (the shank's floor pair makes its contact) -->
    <default class="foot">
      <geom type="sphere" size="0.03" density="0" rgba="0.2 0.2 0.2 1"/>
    </default>
    <default class="hip">
      <joint type="hinge" axis="0 -1 0" range="-80 80" armature="0.1" solimplimit="0 0.8 0.03"
             solreflimit="0.02 1"/>
    </default>
    <default class="knee">
      <joint type="hinge" axis="0 -1 0" range="10 170" armature="0.1" solimplimit="0 0.8 0.03"
             solreflimit="0.02 1"/>
    </default>
    <motor ctrlrange="-100 100" gear="1"/>
    <!-- the authors' contact softness and friction (sliding 0.9; spin and roll unused at condim 3) -->
    <pair condim="3" friction="0.9 0.9 0.1 0.1 0.1" solimp="0 0.8 0.01" solref="0.02 1"/>
  </default>

  <worldbody>
    <light pos="0 -3 3" dir="0 1 -1"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.9 0.9 0.9 1"/>
    <body name="torso" pos="0 0 0">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 -1 0"/>
      <geom name="torso" type="capsule" fromto="-0.3 0 0 0.3 0 0" size="0.05"/>
      <camera name="side" pos="0 -2.5 0.2" xyaxes="1 0 0 0 0 1" mode="trackcom"/>
      <body name="thigh_fl" pos="0.3 0 0">
        <joint name="hip_fl" class="hip"/>
        <geom name="thigh_fl" class="leg" fromto="0 0 0 0 0 -0.283"/>
        <body name="shank_fl" pos="0 0 -0.283">
          <joint name="knee_fl" class="knee"/>
          <geom name="shank_fl" class="leg" fromto="0 0 0 0 0 -0.283"/>
          <geom name="foot_fl" class="foot" pos="0 0 -0.283"/>
          <site name="foot_fl" pos="0 0 -0.283" size="0.01"/>
        </body>
      </body>
      <body name="thigh_fr" pos="0.3 0 0">
        <joint name="hip_fr" class="hip"/>
        <geom name="thigh_fr" class="leg" fromto="0 0 0 0 0 -0.283"/>
        <body name="shank_fr" pos="0 0 -0.283">
          <joint name="knee_fr" class="knee"/>
          <geom name="shank_fr" class="leg" fromto="0 0 0 0 0 -0.283"/>
          <geom name="foot_fr" class="foot" pos="0 0 -0.283"/>
          <site name="foot_fr" pos="0 0 -0.283" size="0.01"/>
        </body>
      </body>
      <body name="thigh_bl" pos="-0.3 0 0">
        <joint name="hip_bl" class="hip"/>
        <geom name="thigh_bl" class="leg" fromto="0 0 0 0 0 -0.283"/>
        <body name="shank_bl" pos="0 0 -0.283">
          <joint name="knee_bl" class="knee"/>
          <geom name="shank_bl" class="leg" fromto="0 0 0 0 0 -0.283"/>
          <geom name="foot_bl" class="foot" pos="0 0 -0.283"/>
          <site name="foot_bl" pos="0 0 -0.283" size="0.01"/>
        </body>
      </body>
      <body name="thigh_br" pos="-0.3 0 0">
        <joint name="hip_br" class="hip"/>
        <geom name="thigh_br" class="leg" fromto="0 0 0 0 0 -0.283"/>
        <body name="shank_br" pos="0 0 -0.283">
          <joint name="knee_br" class="knee"/>
          <geom name="shank_br" class="leg" fromto="0 0 0 0 0 -0.283"/>
          <geom name="foot_br" class="foot" pos="0 0 -0.283"/>
          <site name="foot_br" pos="0 0 -0.283" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- A capsule meets a plane first with one of its end spheres, so the shank pairs give the
         feet (the lower ends) and the knees (the upper ends), and the torso pair the hips (its
         end spheres hold the thighs' upper ends): thigh pairs would only repeat those contacts. -->
    <pair name="floor_shank_fl" geom1="floor" geom2="shank_fl"/>
    <pair name="floor_shank_fr" geom1="floor" geom2="shank_fr"/>
    <pair name="floor_shank_bl" geom1="floor" geom2="shank_bl"/>
    <pair name="floor_shank_br" geom1="floor" geom2="shank_br"/>
    <pair name="floor_torso" geom1="floor" geom2="torso"/>
  </contact>

  <actuator>
    <motor name="hip_fl" joint="hip_fl"/>
    <motor name="knee_fl" joint="knee_fl"/>
    <motor name="hip_fr" joint="hip_fr"/>
    <motor name="knee_fr" joint="knee_fr"/>
    <motor name="hip_bl" joint="hip_bl"/>
    <motor name="knee_bl" joint="knee_bl"/>
    <motor name="hip_br" joint="hip_br"/>
    <motor name="knee_br" joint="knee_br"/>
  </actuator>

  <keyframe>
    <!-- hip -45 deg, knee 90 deg: feet straight under the hips, 0.4002 m below them; the foot
         spheres (radius 0.03) start 1 mm above the floor -->
    <key name="stand" qpos="0 0.4312 0  -0.785398 1.570796  -0.785398 1.570796  -0.785398 1.570796  -0.785398 1.570796"/>
  </keyframe>
</mujoco>
