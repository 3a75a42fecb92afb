<!-- A parked lorry trailer in a container's livery (logistics yards). -->
<mujoco model="trailer">
  <asset><material name="container" texrepeat="1 1"/><material name="metal_black"/></asset>
  <worldbody>
    <geom type="box" size="6.0 1.25 1.3" pos="0 3.0 2.6" material="container"/>
    <geom type="cylinder" size="0.5 1.3" pos="-4.0 3.0 0.5" euler="90 0 0" material="metal_black"/>
    <geom type="cylinder" size="0.5 1.3" pos="4.0 3.0 0.5" euler="90 0 0" material="metal_black"/>
  </worldbody>
</mujoco>
