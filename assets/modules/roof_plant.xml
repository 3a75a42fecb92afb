<!-- Flat roof with a parapet and a set-back plant room (office towers). -->
<mujoco model="roof_plant">
  <asset><material name="slot_roof"/><material name="slot_trim"/></asset>
  <worldbody>
    <geom type="box" size="1 0.2 0.6" pos="0 0.2 0.6" material="slot_trim"/>
    <geom type="box" size="0.6 2.0 1.6" pos="0 4.0 1.6" material="slot_roof"/>
  </worldbody>
</mujoco>
