<!-- A road sign plate on a pole. -->
<mujoco model="road_sign">
  <asset><material name="metal_grey"/><material name="road_sign"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.05 1.3" pos="0 0.3 1.3" material="metal_grey"/>
    <geom type="box" size="0.4 0.03 0.4" pos="0 0.25 2.9" material="road_sign"/>
  </worldbody>
</mujoco>
