<!-- A pair of stone gate piers with ball finials and a black iron gate of bars. -->
<mujoco model="gate_piers">
  <asset><material name="stone"/><material name="metal_black"/></asset>
  <worldbody>
    <geom type="box" size="0.35 0.35 1.3" pos="-1.8 0.3 1.3" material="stone"/>
    <geom type="ellipsoid" size="0.3 0.3 0.3" pos="-1.8 0.3 2.9" material="stone"/>
    <geom type="box" size="0.35 0.35 1.3" pos="1.8 0.3 1.3" material="stone"/>
    <geom type="ellipsoid" size="0.3 0.3 0.3" pos="1.8 0.3 2.9" material="stone"/>
    <geom type="box" size="1.45 0.03 0.04" pos="0 0.3 1.9" material="metal_black"/>
    <geom type="box" size="1.45 0.03 0.04" pos="0 0.3 0.3" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.85" pos="-1.0 0.3 1.1" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.85" pos="-0.5 0.3 1.1" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.85" pos="0.0 0.3 1.1" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.85" pos="0.5 0.3 1.1" material="metal_black"/>
    <geom type="box" size="0.025 0.025 0.85" pos="1.0 0.3 1.1" material="metal_black"/>
  </worldbody>
</mujoco>
