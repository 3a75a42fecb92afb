<!-- A red cylindrical pillar box. -->
<mujoco model="post_box">
  <asset><material name="metal_red"/><material name="metal_black"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.3 0.7" pos="0 0.4 0.75" material="metal_red"/>
    <geom type="ellipsoid" size="0.34 0.34 0.14" pos="0 0.4 1.48" material="metal_red"/>
    <geom type="cylinder" size="0.34 0.05" pos="0 0.4 0.05" material="metal_black"/>
  </worldbody>
</mujoco>
