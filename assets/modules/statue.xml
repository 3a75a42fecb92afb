<!-- A statue on a plinth. -->
<mujoco model="statue">
  <asset><material name="stone"/><material name="metal_green"/></asset>
  <worldbody>
    <geom type="box" size="2.0 2.0 1.0" pos="0 0 1.0" material="stone"/>
    <geom type="cylinder" size="0.6 3.0" pos="0 0 5.0" material="stone"/>
    <geom type="ellipsoid" size="0.8 0.8 1.2" pos="0 0 9.0" material="metal_green"/>
  </worldbody>
</mujoco>
