<!-- A yellow portal crane: two legs, a beam and a jib (docks). -->
<mujoco model="crane">
  <asset><material name="metal_yellow"/></asset>
  <worldbody>
    <geom type="box" size="0.4 0.4 9.0" pos="-4.0 6.0 9.0" material="metal_yellow"/>
    <geom type="box" size="0.4 0.4 9.0" pos="4.0 6.0 9.0" material="metal_yellow"/>
    <geom type="box" size="4.6 0.6 0.6" pos="0 6.0 18.0" material="metal_yellow"/>
    <geom type="box" size="0.4 9.0 0.4" pos="0 -1.0 18.8" material="metal_yellow"/>
    <geom type="box" size="0.2 0.2 3.0" pos="0 -6.0 15.5" material="metal_grey"/>
  </worldbody>
  <asset><material name="metal_grey"/></asset>
</mujoco>
