<!-- A deep steel canopy over loading bays (docks). -->
<mujoco model="loading_canopy">
  <asset><material name="metal_grey"/></asset>
  <worldbody>
    <geom type="box" size="1 2.0 0.12" pos="0 -2.0 5.2" material="metal_grey"/>
  </worldbody>
</mujoco>
