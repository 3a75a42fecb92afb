<!-- A suburban porch: a small glazed box with a pitched canopy in front of the door. -->
<mujoco model="porch">
  <asset><material name="slot_ground" texrepeat="0.5 1"/><material name="slot_roof"/></asset>
  <worldbody>
    <geom type="box" size="1.0 0.75 1.25" pos="-1.6 -0.75 1.25" material="slot_ground"/>
    <geom type="box" size="1.1 0.9 0.07" pos="-1.6 -0.8 2.65" euler="-25 0 0" material="slot_roof"/>
  </worldbody>
</mujoco>
