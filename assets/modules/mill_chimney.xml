<!-- A tall square brick mill chimney behind the roofline. -->
<mujoco model="mill_chimney">
  <asset><material name="slot_wall" texrepeat="0.5 3"/></asset>
  <worldbody>
    <geom type="box" size="0.9 0.9 7.0" pos="0 6.0 7.0" material="slot_wall"/>
    <geom type="box" size="1.1 1.1 0.3" pos="0 6.0 14.2" material="slot_wall"/>
  </worldbody>
</mujoco>
