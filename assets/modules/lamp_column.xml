<!-- A tall galvanised lighting column with one long outreach arm over the road (precincts, yards). -->
<mujoco model="lamp_column">
  <asset><material name="metal_grey"/><material name="lantern"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.11 4.0" pos="0 0.3 4.0" material="metal_grey"/>
    <geom type="box" size="0.05 0.8 0.05" pos="0 -0.5 7.9" euler="8 0 0" material="metal_grey"/>
    <geom type="box" size="0.16 0.4 0.07" pos="0 -1.4 7.8" material="lantern"/>
  </worldbody>
</mujoco>
