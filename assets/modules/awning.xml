<!-- A striped awning over the shop window (scaled to the building's width). -->
<mujoco model="awning">
  <asset><material name="awning" texrepeat="2 1"/></asset>
  <worldbody>
    <geom type="box" size="0.85 0.7 0.06" pos="0 -0.65 2.45" euler="-18 0 0" material="awning"/>
  </worldbody>
</mujoco>
