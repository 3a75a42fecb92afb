<!-- A park pavilion / bandstand: a round roof on posts. -->
<mujoco model="pavilion">
  <asset><material name="wood"/><material name="roof_slate"/><material name="metal_green"/></asset>
  <worldbody>
    <geom type="cylinder" size="4.0 0.3" pos="0 0 0.3" material="wood"/>
    <geom type="cylinder" size="0.12 1.6" pos="3.5 0 2.2" material="metal_green"/>
    <geom type="cylinder" size="0.12 1.6" pos="-3.5 0 2.2" material="metal_green"/>
    <geom type="cylinder" size="0.12 1.6" pos="0 3.5 2.2" material="metal_green"/>
    <geom type="cylinder" size="0.12 1.6" pos="0 -3.5 2.2" material="metal_green"/>
    <geom type="ellipsoid" size="4.5 4.5 1.4" pos="0 0 4.2" material="roof_slate"/>
  </worldbody>
</mujoco>
