<!-- A long timber planter with low shrubs (precincts, campuses). -->
<mujoco model="planter_box">
  <asset><material name="wood"/><material name="hedge"/></asset>
  <worldbody>
    <geom type="box" size="1.4 0.5 0.35" pos="0 0.9 0.35" material="wood"/>
    <geom type="ellipsoid" size="1.3 0.5 0.45" pos="0 0.9 0.8" material="hedge"/>
  </worldbody>
</mujoco>
