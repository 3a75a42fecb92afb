<!-- A steel-and-glass entrance canopy on thin columns (office towers). -->
<mujoco model="canopy">
  <asset><material name="metal_grey"/></asset>
  <worldbody>
    <geom type="box" size="3.0 1.6 0.1" pos="0 -1.6 3.6" material="metal_grey"/>
    <geom type="cylinder" size="0.08 1.8" pos="-2.8 -3.0 1.8" material="metal_grey"/>
    <geom type="cylinder" size="0.08 1.8" pos="2.8 -3.0 1.8" material="metal_grey"/>
  </worldbody>
</mujoco>
