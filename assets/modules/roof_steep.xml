<!-- Steep pitched roof, ridge along the frontage, 52 degree slopes (market-town timber houses). -->
<mujoco model="roof_steep">
  <asset><material name="slot_roof" texrepeat="2 2"/></asset>
  <worldbody>
    <geom type="box" size="1.04 3.3 0.08" pos="0 2.0 2.56" euler="52 0 0" material="slot_roof"/>
    <geom type="box" size="1.04 3.3 0.08" pos="0 6.0 2.56" euler="-52 0 0" material="slot_roof"/>
  </worldbody>
</mujoco>
