<!-- A parked van or lorry box (docks). -->
<mujoco model="van">
  <asset><material name="container"/><material name="car_cabin"/></asset>
  <worldbody>
    <geom type="box" size="2.6 1.1 1.2" pos="-0.6 -1.2 1.6" material="container"/>
    <geom type="box" size="0.8 1.05 0.9" pos="2.8 -1.2 1.3" material="car_cabin"/>
  </worldbody>
</mujoco>
