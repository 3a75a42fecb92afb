<!-- A cast-iron street clock on a fluted column. -->
<mujoco model="street_clock">
  <asset><material name="metal_green"/><material name="lantern"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.16 1.8" pos="0 0.4 1.8" material="metal_green"/>
    <geom type="cylinder" size="0.45 0.12" pos="0 0.4 4.0" euler="90 0 0" material="lantern"/>
    <geom type="cylinder" size="0.5 0.1" pos="0 0.4 4.0" euler="90 0 0" material="metal_green"/>
  </worldbody>
</mujoco>
