<!-- A jettied upper storey: the first floor oversails the ground floor (timber-framed houses). -->
<mujoco model="jetty">
  <asset><material name="slot_facade" texrepeat="1 0.5"/><material name="wood"/></asset>
  <worldbody>
    <geom type="box" size="1 0.3 1.6" pos="0 -0.3 4.8" material="slot_facade"/>
    <geom type="box" size="1 0.35 0.1" pos="0 -0.3 3.15" material="wood"/>
  </worldbody>
</mujoco>
