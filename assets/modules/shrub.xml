<!-- A garden shrub. -->
<mujoco model="shrub">
  <asset><material name="foliage"/></asset>
  <worldbody>
    <geom type="ellipsoid" size="0.9 0.9 0.75" pos="0 0 0.6" material="foliage"/>
    <geom type="ellipsoid" size="0.6 0.6 0.5" pos="0.6 0.3 0.5" material="foliage"/>
  </worldbody>
</mujoco>
