<!-- White football goalposts. -->
<mujoco model="goal">
  <asset><material name="lantern"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.06 1.2" pos="-3.6 0 1.2" material="lantern"/>
    <geom type="cylinder" size="0.06 1.2" pos="3.6 0 1.2" material="lantern"/>
    <geom type="box" size="3.66 0.06 0.06" pos="0 0 2.4" material="lantern"/>
  </worldbody>
</mujoco>
