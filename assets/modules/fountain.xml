<!-- A round fountain basin with a column. -->
<mujoco model="fountain">
  <asset><material name="stone"/><material name="water"/></asset>
  <worldbody>
    <geom type="cylinder" size="5.0 0.4" pos="0 0 0.4" material="stone"/>
    <geom type="cylinder" size="4.5 0.05" pos="0 0 0.78" material="water"/>
    <geom type="cylinder" size="0.5 1.5" pos="0 0 1.5" material="stone"/>
  </worldbody>
</mujoco>
