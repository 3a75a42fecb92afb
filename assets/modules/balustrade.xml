<!-- One bay of a stone balustrade on a parapet (classical roofs), replicated along the roofline. -->
<mujoco model="balustrade">
  <asset><material name="slot_trim"/></asset>
  <worldbody>
    <geom type="box" size="0.6 0.25 0.08" pos="0 0.25 0.08" material="slot_trim"/>
    <geom type="cylinder" size="0.08 0.3" pos="-0.3 0.25 0.46" material="slot_trim"/>
    <geom type="cylinder" size="0.08 0.3" pos="0.0 0.25 0.46" material="slot_trim"/>
    <geom type="cylinder" size="0.08 0.3" pos="0.3 0.25 0.46" material="slot_trim"/>
    <geom type="box" size="0.6 0.25 0.07" pos="0 0.25 0.83" material="slot_trim"/>
  </worldbody>
</mujoco>
