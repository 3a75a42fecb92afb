<!-- A roadside advertising hoarding on two posts. -->
<mujoco model="billboard">
  <asset><material name="fascia" texrepeat="1 1"/><material name="metal_grey"/></asset>
  <worldbody>
    <geom type="box" size="3.0 0.08 1.2" pos="0 1.0 3.4" material="fascia"/>
    <geom type="cylinder" size="0.1 1.2" pos="-2.0 1.1 1.2" material="metal_grey"/>
    <geom type="cylinder" size="0.1 1.2" pos="2.0 1.1 1.2" material="metal_grey"/>
  </worldbody>
</mujoco>
