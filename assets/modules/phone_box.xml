<!-- A red telephone kiosk. -->
<mujoco model="phone_box">
  <asset><material name="metal_red"/></asset>
  <worldbody>
    <geom type="box" size="0.5 0.5 1.25" pos="0 0.9 1.25" material="metal_red"/>
    <geom type="ellipsoid" size="0.55 0.55 0.18" pos="0 0.9 2.55" material="metal_red"/>
  </worldbody>
</mujoco>
