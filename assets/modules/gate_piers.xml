<!-- A pair of stone gate piers with ball finials and black gates. -->
<mujoco model="gate_piers">
  <asset><material name="stone"/><material name="metal_black"/></asset>
  <worldbody>
    <geom type="box" size="0.35 0.35 1.3" pos="-1.8 0.3 1.3" material="stone"/>
    <geom type="ellipsoid" size="0.3 0.3 0.3" pos="-1.8 0.3 2.9" material="stone"/>
    <geom type="box" size="0.35 0.35 1.3" pos="1.8 0.3 1.3" material="stone"/>
    <geom type="ellipsoid" size="0.3 0.3 0.3" pos="1.8 0.3 2.9" material="stone"/>
    <geom type="box" size="1.45 0.03 0.9" pos="0 0.3 1.1" material="metal_black"/>
  </worldbody>
</mujoco>
