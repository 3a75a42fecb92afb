<!-- An allotment shed: a timber box with a pent roof. -->
<mujoco model="shed">
  <asset><material name="wood"/><material name="roof_flat"/></asset>
  <worldbody>
    <geom type="box" size="1.2 0.9 1.0" pos="0 0 1.0" material="wood"/>
    <geom type="box" size="1.35 1.05 0.05" pos="0 0 2.1" euler="8 0 0" material="roof_flat"/>
  </worldbody>
</mujoco>
