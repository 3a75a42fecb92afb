<!-- Shipping containers stacked two high, side on to the street (docks yards). -->
<mujoco model="container_stack">
  <asset><material name="container"/></asset>
  <worldbody>
    <geom type="box" size="6.0 1.2 1.3" pos="0 2.5 1.3" material="container"/>
    <geom type="box" size="6.0 1.2 1.3" pos="0.4 2.5 3.9" material="container"/>
    <geom type="box" size="6.0 1.2 1.3" pos="-0.3 5.2 1.3" material="container"/>
  </worldbody>
</mujoco>
