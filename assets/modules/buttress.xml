<!-- A stepped stone buttress against the facade (college). -->
<mujoco model="buttress">
  <asset><material name="slot_facade" texrepeat="0.5 1"/></asset>
  <worldbody>
    <geom type="box" size="0.4 0.6 2.4" pos="0 -0.6 2.4" material="slot_facade"/>
    <geom type="box" size="0.35 0.35 1.6" pos="0 -0.35 6.2" material="slot_facade"/>
  </worldbody>
</mujoco>
