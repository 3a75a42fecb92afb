<!-- A shop sign board above the shop window (scaled to the building's width). -->
<mujoco model="fascia">
  <asset><material name="fascia"/></asset>
  <worldbody>
    <geom type="box" size="0.9 0.08 0.42" pos="0 -0.08 3.05" material="fascia"/>
  </worldbody>
</mujoco>
