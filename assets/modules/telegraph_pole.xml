<!-- A timber telegraph pole with a cross-arm. -->
<mujoco model="telegraph_pole">
  <asset><material name="bark"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.13 4.5" pos="0 0.4 4.5" material="bark"/>
    <geom type="box" size="0.7 0.06 0.06" pos="0 0.4 8.5" material="bark"/>
  </worldbody>
</mujoco>
