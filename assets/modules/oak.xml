<!-- A large parkland oak: thick trunk, broad irregular crown. -->
<mujoco model="oak">
  <asset><material name="bark"/><material name="foliage"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.45 2.0" pos="0 0 2.0" material="bark"/>
    <geom type="ellipsoid" size="4.0 4.0 3.0" pos="0 0 6.5" material="foliage"/>
    <geom type="ellipsoid" size="2.6 2.6 2.2" pos="2.8 0.8 5.2" material="foliage"/>
    <geom type="ellipsoid" size="2.4 2.4 2.0" pos="-2.6 -1.0 5.6" material="foliage"/>
  </worldbody>
</mujoco>
