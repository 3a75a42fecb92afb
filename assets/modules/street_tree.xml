<!-- A street tree: trunk and a rounded crown of three lobes. -->
<mujoco model="street_tree">
  <asset><material name="bark"/><material name="foliage"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.2 1.5" pos="0 1.0 1.5" material="bark"/>
    <geom type="ellipsoid" size="2.0 2.0 2.2" pos="0 1.0 4.6" material="foliage"/>
    <geom type="ellipsoid" size="1.3 1.3 1.2" pos="1.2 1.3 4.0" material="foliage"/>
    <geom type="ellipsoid" size="1.2 1.2 1.1" pos="-1.1 0.6 4.4" material="foliage"/>
  </worldbody>
</mujoco>
