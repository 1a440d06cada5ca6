<?xml version="1.0" encoding="utf-8"?>
<!--
  A street of blocks under the physical sky: a low afternoon sun in a slightly hazy sky, the
  only light. Z up, metres. Regenerate the meshes with scenes/generate_examples.py.
-->
<scene version="2">
  <mesh name="ground" path="ground.obj" material="ground"/>
  <mesh name="blocks" path="blocks.obj" material="plaster"/>
  <renderSettings>
    <imageWidth>640</imageWidth>
    <imageHeight>360</imageHeight>
    <spp>64</spp>
    <maxDepth>6</maxDepth>
    <integrator>path</integrator>
    <filter type="gaussian"/>
  </renderSettings>
  <environment type="sky">
    <sunElevation>22</sunElevation>
    <sunAzimuth>-35</sunAzimuth>
    <dustDensity>2</dustDensity>
    <groundAlbedo r="0.25" g="0.24" b="0.22"/>
    <intensity r="6" g="6" b="6"/>
  </environment>
  <camera>
    <pos x="-22" y="-1" z="1.7"/>
    <lookAt x="0" y="0" z="3"/>
    <up x="0" y="0" z="1"/>
    <angle>50</angle>
  </camera>
  <materials>
    <mat type="diffuse" name="ground"><color r="0.3" g="0.29" b="0.27"/></mat>
    <mat type="orenNayar" name="plaster"><color r="0.7" g="0.62" b="0.52"/><sigma>0.3</sigma></mat>
  </materials>
  <objects>
    <obj name="ground"><prim name="ground"/></obj>
    <obj name="blocks"><prim name="blocks"/></obj>
  </objects>
</scene>
