<!-- A grey steel palisade fence panel, 3 m, on the frontage line (yards). -->
<mujoco model="palisade">
  <asset><material name="metal_grey"/></asset>
  <worldbody>
    <geom type="box" size="1.5 0.04 0.05" pos="0 0.2 1.9" material="metal_grey"/>
    <geom type="box" size="1.5 0.04 0.05" pos="0 0.2 0.4" material="metal_grey"/>
    <geom type="box" size="0.05 0.05 1.2" pos="-1.5 0.2 1.2" material="metal_grey"/>
    <geom type="box" size="0.05 0.05 1.2" pos="0.0 0.2 1.2" material="metal_grey"/>
  </worldbody>
</mujoco>
