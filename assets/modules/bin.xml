<!-- A litter bin. -->
<mujoco model="bin">
  <asset><material name="metal_green"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.28 0.5" pos="0 0.5 0.5" material="metal_green"/>
  </worldbody>
</mujoco>
