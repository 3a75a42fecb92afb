<!-- A flower bed. -->
<mujoco model="flower_bed">
  <asset><material name="flowers" texrepeat="2 1"/></asset>
  <worldbody>
    <geom type="box" size="2.0 0.7 0.12" pos="0 0 0.12" material="flowers"/>
  </worldbody>
</mujoco>
