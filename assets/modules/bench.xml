<!-- A wooden bench on cast-iron legs. -->
<mujoco model="bench">
  <asset><material name="wood"/><material name="metal_black"/></asset>
  <worldbody>
    <geom type="box" size="0.9 0.25 0.04" pos="0 0.8 0.45" material="wood"/>
    <geom type="box" size="0.9 0.04 0.25" pos="0 1.05 0.75" material="wood"/>
    <geom type="box" size="0.05 0.25 0.22" pos="-0.8 0.8 0.22" material="metal_black"/>
    <geom type="box" size="0.05 0.25 0.22" pos="0.8 0.8 0.22" material="metal_black"/>
  </worldbody>
</mujoco>
