<!-- A parked car at the kerb (kerb frame: x along the kerb, y towards the buildings, road at y<0). -->
<mujoco model="car">
  <asset><material name="car_body"/><material name="car_cabin"/></asset>
  <worldbody>
    <geom type="box" size="2.1 0.85 0.42" pos="0 -0.95 0.62" material="car_body"/>
    <geom type="box" size="1.35 0.72 0.3" pos="0.1 -0.95 1.34" material="car_cabin"/>
  </worldbody>
</mujoco>
