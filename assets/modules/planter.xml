<!-- A square concrete planter with a small tree (business plazas). -->
<mujoco model="planter">
  <asset><material name="concrete"/><material name="foliage"/><material name="bark"/></asset>
  <worldbody>
    <geom type="box" size="1.0 1.0 0.4" pos="0 0 0.4" material="concrete"/>
    <geom type="cylinder" size="0.12 1.0" pos="0 0 1.6" material="bark"/>
    <geom type="ellipsoid" size="1.2 1.2 1.4" pos="0 0 3.2" material="foliage"/>
  </worldbody>
</mujoco>
