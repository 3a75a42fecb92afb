<!-- Flat roof: a parapet along the front edge. Building frame: x along the frontage (scaled to the
     building's half width), y into the building (front face at y=0), z up from the eaves. -->
<mujoco model="roof_parapet">
  <asset><material name="slot_roof"/></asset>
  <worldbody>
    <geom type="box" size="1 0.25 0.35" pos="0 0.25 0.35" material="slot_roof"/>
  </worldbody>
</mujoco>
