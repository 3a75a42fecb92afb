<!-- A tall floodlight mast with a lamp bank (docks, yards). -->
<mujoco model="floodlight">
  <asset><material name="metal_grey"/><material name="lantern"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.15 5.5" pos="0 0.4 5.5" material="metal_grey"/>
    <geom type="box" size="0.7 0.2 0.35" pos="0 0.2 11.0" material="lantern"/>
  </worldbody>
</mujoco>
