<!-- A row of three steel cycle hoops. -->
<mujoco model="bike_rack">
  <asset><material name="metal_grey"/></asset>
  <worldbody>
    <geom type="box" size="0.03 0.3 0.03" pos="-0.8 0.6 0.8" material="metal_grey"/>
    <geom type="box" size="0.03 0.03 0.4" pos="-0.8 0.3 0.4" material="metal_grey"/>
    <geom type="box" size="0.03 0.03 0.4" pos="-0.8 0.9 0.4" material="metal_grey"/>
    <geom type="box" size="0.03 0.3 0.03" pos="0 0.6 0.8" material="metal_grey"/>
    <geom type="box" size="0.03 0.03 0.4" pos="0 0.3 0.4" material="metal_grey"/>
    <geom type="box" size="0.03 0.03 0.4" pos="0 0.9 0.4" material="metal_grey"/>
    <geom type="box" size="0.03 0.3 0.03" pos="0.8 0.6 0.8" material="metal_grey"/>
    <geom type="box" size="0.03 0.03 0.4" pos="0.8 0.3 0.4" material="metal_grey"/>
    <geom type="box" size="0.03 0.03 0.4" pos="0.8 0.9 0.4" material="metal_grey"/>
  </worldbody>
</mujoco>
