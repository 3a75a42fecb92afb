<!-- A tall weldmesh fence panel, 3 m, on grey posts (sports grounds, yards); the mesh is see-through (alpha). -->
<mujoco model="chain_fence">
  <asset><material name="metal_grey"/><material name="mesh"/></asset>
  <worldbody>
    <geom type="cylinder" size="0.04 1.5" pos="-1.5 0.2 1.5" material="metal_grey"/>
    <geom type="box" size="1.5 0.01 1.4" pos="0 0.2 1.5" material="mesh" rgba="1 1 1 0.45"/>
    <geom type="box" size="1.5 0.03 0.03" pos="0 0.2 2.95" material="metal_grey"/>
  </worldbody>
</mujoco>
