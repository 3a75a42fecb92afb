<!-- A tall narrow poplar. -->
<mujoco model="poplar">
  <asset><material name="bark"/><material name="foliage"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.2 1.5" pos="0 0 1.5" material="bark"/>
    <geom type="ellipsoid" size="1.2 1.2 5.0" pos="0 0 7.0" material="foliage"/>
  </worldbody>
</mujoco>
