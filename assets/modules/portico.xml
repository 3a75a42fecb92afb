<!-- A doorcase portico: two white columns carrying a flat entablature (stucco terraces). -->
<mujoco model="portico">
  <asset><material name="slot_trim"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.14 1.4" pos="-1.9 -0.9 1.4" material="slot_trim"/>
    <geom type="cylinder" size="0.14 1.4" pos="-0.5 -0.9 1.4" material="slot_trim"/>
    <geom type="box" size="0.95 1.0 0.15" pos="-1.2 -0.55 2.95" material="slot_trim"/>
  </worldbody>
</mujoco>
