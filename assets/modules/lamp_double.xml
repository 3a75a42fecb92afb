<!-- A tall grey twin-arm street light (office districts). -->
<mujoco model="lamp_double">
  <asset><material name="metal_grey"/><material name="lantern"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.09 3.5" pos="0 0.3 3.5" material="metal_grey"/>
    <geom type="box" size="0.9 0.05 0.05" pos="0 0.3 6.9" material="metal_grey"/>
    <geom type="box" size="0.35 0.14 0.06" pos="-1.0 0.3 6.85" material="lantern"/>
    <geom type="box" size="0.35 0.14 0.06" pos="1.0 0.3 6.85" material="lantern"/>
  </worldbody>
</mujoco>
