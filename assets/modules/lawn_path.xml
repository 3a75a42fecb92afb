<!-- A gravel path strip along the frontage, 6 m (parks, quads). -->
<mujoco model="lawn_path">
  <asset><material name="gravel" texrepeat="3 1"/></asset>
  <worldbody>
    <geom type="box" size="3.0 1.0 0.04" pos="0 4.5 0.04" material="gravel"/>
  </worldbody>
</mujoco>
