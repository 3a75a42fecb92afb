<!-- A churchyard headstone with a rounded top, and a small kerbed grave. -->
<mujoco model="headstone">
  <asset><material name="stone"/><material name="gravel"/></asset>
  <worldbody>
    <geom type="box" size="0.4 0.08 0.45" pos="0 0 0.45" material="stone"/>
    <geom type="cylinder" size="0.4 0.08" pos="0 0 0.9" euler="90 0 0" material="stone"/>
    <geom type="box" size="0.45 0.9 0.08" pos="0 1.0 0.08" material="gravel"/>
  </worldbody>
</mujoco>
