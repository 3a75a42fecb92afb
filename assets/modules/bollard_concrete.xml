<!-- A squat concrete bollard (precincts, concrete districts). -->
<mujoco model="bollard_concrete">
  <asset><material name="concrete"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.3 0.35" pos="0 0.3 0.35" material="concrete"/>
  </worldbody>
</mujoco>
