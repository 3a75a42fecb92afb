<!-- A tall steel street light with a long flat head. -->
<mujoco model="lamp_modern">
  <asset><material name="metal_grey"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.09 3.5" pos="0 0.3 3.5" material="metal_grey"/>
    <geom type="box" size="0.12 0.9 0.06" pos="0 -0.5 7.0" material="metal_grey"/>
  </worldbody>
</mujoco>
