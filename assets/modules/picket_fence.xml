<!-- A white timber picket fence, 3 m: rails and eight pickets. -->
<mujoco model="picket_fence">
  <asset><material name="lantern"/></asset>
  <worldbody>
    <geom type="box" size="1.5 0.02 0.03" pos="0 0.25 0.75" material="lantern"/>
    <geom type="box" size="1.5 0.02 0.03" pos="0 0.25 0.3" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="-1.3 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="-0.93 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="-0.56 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="-0.19 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="0.19 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="0.56 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="0.93 0.22 0.5" material="lantern"/>
    <geom type="box" size="0.05 0.02 0.5" pos="1.3 0.22 0.5" material="lantern"/>
  </worldbody>
</mujoco>
