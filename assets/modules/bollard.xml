<!-- A short black bollard. -->
<mujoco model="bollard">
  <asset><material name="metal_black"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.12 0.45" pos="0 0.3 0.45" material="metal_black"/>
  </worldbody>
</mujoco>
