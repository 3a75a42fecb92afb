<!-- Two wheelie bins at the kerb. -->
<mujoco model="wheelie_bin">
  <asset><material name="metal_green"/><material name="metal_black"/></asset>
  <worldbody>
    <geom type="box" size="0.3 0.35 0.5" pos="-0.35 0.8 0.5" material="metal_green"/>
    <geom type="box" size="0.32 0.38 0.04" pos="-0.35 0.8 1.03" material="metal_green"/>
    <geom type="box" size="0.3 0.35 0.5" pos="0.35 0.8 0.5" material="metal_black"/>
    <geom type="box" size="0.32 0.38 0.04" pos="0.35 0.8 1.03" material="metal_black"/>
  </worldbody>
</mujoco>
