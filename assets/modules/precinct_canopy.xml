<!-- A continuous flat concrete canopy over shopfronts (precincts), stretched to the building. -->
<mujoco model="precinct_canopy">
  <asset><material name="concrete"/></asset>
  <worldbody>
    <geom type="box" size="1 1.8 0.22" pos="0 -1.8 3.3" material="concrete"/>
  </worldbody>
</mujoco>
