<!-- A chimney stack with pots, on the ridge. -->
<mujoco model="chimney">
  <asset><material name="slot_wall" texrepeat="0.5 0.5"/><material name="roof_clay"/></asset>
  <worldbody>
    <geom type="box" size="0.45 0.35 0.9" pos="0 4.0 3.2" material="slot_wall"/>
    <geom type="cylinder" size="0.12 0.25" pos="-0.2 4.0 4.3" material="roof_clay"/>
    <geom type="cylinder" size="0.12 0.25" pos="0.2 4.0 4.3" material="roof_clay"/>
  </worldbody>
</mujoco>
