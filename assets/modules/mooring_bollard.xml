<!-- A squat mooring bollard on the quay edge (docks). -->
<mujoco model="mooring_bollard">
  <asset><material name="metal_yellow"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.3 0.35" pos="0 0.4 0.35" material="metal_yellow"/>
    <geom type="ellipsoid" size="0.42 0.42 0.15" pos="0 0.4 0.75" material="metal_yellow"/>
  </worldbody>
</mujoco>
