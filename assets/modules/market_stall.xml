<!-- A market stall: a trestle of goods under a striped canopy. -->
<mujoco model="market_stall">
  <asset><material name="awning" texrepeat="2 1"/><material name="shopfront" texrepeat="0.5 0.5"/><material name="wood"/></asset>
  <worldbody>
    <geom type="box" size="1.5 0.8 0.45" pos="0 0 0.45" material="shopfront"/>
    <geom type="box" size="1.7 1.1 0.05" pos="0 0 2.3" material="awning"/>
    <geom type="cylinder" size="0.04 1.15" pos="-1.6 -1.0 1.15" material="wood"/>
    <geom type="cylinder" size="0.04 1.15" pos="1.6 -1.0 1.15" material="wood"/>
  </worldbody>
</mujoco>
