<!-- Pallets and crates. -->
<mujoco model="crates">
  <asset><material name="wood"/></asset>
  <worldbody>
    <geom type="box" size="0.6 0.6 0.5" pos="0 1.0 0.5" material="wood"/>
    <geom type="box" size="0.5 0.5 0.4" pos="1.2 1.2 0.4" material="wood"/>
    <geom type="box" size="0.45 0.45 0.35" pos="0.1 1.0 1.35" material="wood"/>
  </worldbody>
</mujoco>
