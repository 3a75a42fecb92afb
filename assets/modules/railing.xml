<!-- Black iron railings, 3.5 m: top and bottom rails and four posts (terrace front areas). -->
<mujoco model="railing">
  <asset><material name="metal_black"/></asset>
  <worldbody>
    <geom type="box" size="1.7 0.03 0.03" pos="0 0.3 0.95" material="metal_black"/>
    <geom type="box" size="1.7 0.03 0.03" pos="0 0.3 0.15" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.5" pos="-1.25 0.3 0.55" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.5" pos="0.0 0.3 0.55" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.5" pos="1.25 0.3 0.55" material="metal_black"/>
  </worldbody>
</mujoco>
