<!-- A black cast-iron lamp post with a lantern. -->
<mujoco model="lamp_victorian">
  <asset><material name="metal_black"/><material name="lantern"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.14 0.4" pos="0 0.3 0.4" material="metal_black"/>
    <geom type="cylinder" size="0.07 1.7" pos="0 0.3 2.1" material="metal_black"/>
    <geom type="box" size="0.22 0.22 0.3" pos="0 0.3 4.0" material="lantern"/>
    <geom type="ellipsoid" size="0.26 0.26 0.1" pos="0 0.3 4.35" material="metal_black"/>
  </worldbody>
</mujoco>
