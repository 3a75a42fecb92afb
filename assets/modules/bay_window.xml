<!-- A two-storey canted bay window in front of the facade (terraces). -->
<mujoco model="bay_window">
  <asset><material name="slot_facade" texrepeat="0.5 1"/><material name="slot_trim"/></asset>
  <worldbody>
    <geom type="box" size="1.1 0.45 3.3" pos="0 -0.45 3.3" material="slot_facade"/>
    <geom type="box" size="0.5 0.35 3.3" pos="-1.25 -0.3 3.3" euler="0 0 35" material="slot_facade"/>
    <geom type="box" size="0.5 0.35 3.3" pos="1.25 -0.3 3.3" euler="0 0 -35" material="slot_facade"/>
    <geom type="box" size="1.3 0.6 0.12" pos="0 -0.5 6.7" material="slot_trim"/>
  </worldbody>
</mujoco>
