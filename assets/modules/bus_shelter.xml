<!-- A bus shelter: glazed back and sides under a flat roof, an advert panel. -->
<mujoco model="bus_shelter">
  <asset><material name="metal_grey"/><material name="glass_curtain" texrepeat="0.5 0.5"/><material name="fascia"/></asset>
  <worldbody>
    <geom type="box" size="1.8 0.05 1.1" pos="0 1.6 1.2" material="glass_curtain"/>
    <geom type="box" size="0.05 0.7 1.1" pos="-1.8 0.9 1.2" material="glass_curtain"/>
    <geom type="box" size="0.6 0.06 0.9" pos="1.7 0.9 1.3" euler="0 0 90" material="fascia"/>
    <geom type="box" size="1.9 0.8 0.06" pos="0 0.9 2.35" material="metal_grey"/>
  </worldbody>
</mujoco>
