<!-- A clipped yew cone on a square base (formal gardens). -->
<mujoco model="topiary">
  <asset><material name="hedge"/></asset>
  <worldbody>
    <geom type="box" size="0.7 0.7 0.4" pos="0 0 0.4" material="hedge"/>
    <geom type="ellipsoid" size="0.8 0.8 1.6" pos="0 0 2.2" material="hedge"/>
    <geom type="ellipsoid" size="0.35 0.35 0.5" pos="0 0 4.0" material="hedge"/>
  </worldbody>
</mujoco>
