<!-- A granite bollard with a domed top (old streets, colleges). -->
<mujoco model="bollard_stone">
  <asset><material name="stone"/></asset>
  <worldbody>
    <geom type="box" size="0.2 0.2 0.4" pos="0 0.3 0.4" material="stone"/>
    <geom type="ellipsoid" size="0.22 0.22 0.14" pos="0 0.3 0.82" material="stone"/>
  </worldbody>
</mujoco>
