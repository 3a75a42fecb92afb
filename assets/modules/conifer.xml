<!-- A conifer: a narrow stack of dark cones (ellipsoids). -->
<mujoco model="conifer">
  <asset><material name="bark"/><material name="hedge"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.2 1.0" pos="0 0 1.0" material="bark"/>
    <geom type="ellipsoid" size="1.8 1.8 2.2" pos="0 0 3.2" material="hedge"/>
    <geom type="ellipsoid" size="1.3 1.3 1.8" pos="0 0 5.6" material="hedge"/>
    <geom type="ellipsoid" size="0.7 0.7 1.3" pos="0 0 7.6" material="hedge"/>
  </worldbody>
</mujoco>
