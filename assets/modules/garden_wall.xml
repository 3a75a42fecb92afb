<!-- A low front-garden wall, 3 m, in the style's wall material, with a coping and a pier. -->
<mujoco model="garden_wall">
  <asset><material name="slot_wall" texrepeat="1 0.2"/><material name="slot_trim"/></asset>
  <worldbody>
    <geom type="box" size="1.5 0.12 0.4" pos="0 0.3 0.4" material="slot_wall"/>
    <geom type="box" size="1.55 0.16 0.05" pos="0 0.3 0.85" material="slot_trim"/>
    <geom type="box" size="0.2 0.2 0.55" pos="1.4 0.3 0.55" material="slot_wall"/>
  </worldbody>
</mujoco>
