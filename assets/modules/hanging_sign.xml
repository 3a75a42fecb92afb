<!-- A hanging pub/shop sign on a bracket, perpendicular to the facade. -->
<mujoco model="hanging_sign">
  <asset><material name="metal_black"/><material name="fascia" texrepeat="0.5 1"/></asset>
  <worldbody>
    <geom type="box" size="0.03 0.55 0.03" pos="0 -0.55 4.6" material="metal_black"/>
    <geom type="box" size="0.04 0.4 0.45" pos="0 -0.7 4.0" euler="0 0 90" material="fascia"/>
  </worldbody>
</mujoco>
