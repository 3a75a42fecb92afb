<!-- Pitched roof, ridge along the frontage, 37 degree slopes (terraces, houses). -->
<mujoco model="roof_gable">
  <asset><material name="slot_roof" texrepeat="2 1"/></asset>
  <worldbody>
    <geom type="box" size="1.04 2.6 0.08" pos="0 2.0 1.5" euler="36.87 0 0" material="slot_roof"/>
    <geom type="box" size="1.04 2.6 0.08" pos="0 6.0 1.5" euler="-36.87 0 0" material="slot_roof"/>
  </worldbody>
</mujoco>
