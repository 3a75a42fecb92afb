<!-- A clipped hedge segment, 3 m long (front gardens, park edges). -->
<mujoco model="hedge">
  <asset><material name="hedge" texrepeat="1.5 0.5"/></asset>
  <worldbody>
    <geom type="box" size="1.45 0.45 0.65" pos="0 0.6 0.65" material="hedge"/>
  </worldbody>
</mujoco>
