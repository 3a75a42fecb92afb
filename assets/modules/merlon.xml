<!-- One merlon of a crenellated parapet (replicated along the roofline). -->
<mujoco model="merlon">
  <asset><material name="slot_facade" texrepeat="0.5 0.5"/></asset>
  <worldbody>
    <geom type="box" size="0.45 0.35 0.5" pos="0 0.35 0.5" material="slot_facade"/>
  </worldbody>
</mujoco>
