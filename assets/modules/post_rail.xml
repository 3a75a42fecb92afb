<!-- A timber post-and-rail fence, 3 m (woods, fields). -->
<mujoco model="post_rail">
  <asset><material name="wood"/></asset>
  <worldbody>
    <geom type="box" size="0.07 0.07 0.6" pos="-1.5 0.3 0.6" material="wood"/>
    <geom type="box" size="1.5 0.03 0.07" pos="0 0.3 1.0" material="wood"/>
    <geom type="box" size="1.5 0.03 0.07" pos="0 0.3 0.55" material="wood"/>
  </worldbody>
</mujoco>
