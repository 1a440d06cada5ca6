<?xml version="1.0" encoding="utf-8"?>
<!--
  Objects on a floor, lit only by an image environment (studio.exr: a generated lat-long studio
  map with a warm key softbox, a cool rim light and an overhead strip). Z up, metres.
  Regenerate the map and meshes with scenes/generate_examples.py.
-->
<scene version="2">
  <mesh name="floor" path="floor.ply" material="floor"/>
  <mesh name="sphere" path="sphere.ply"/>
  <renderSettings>
    <imageWidth>640</imageWidth>
    <imageHeight>400</imageHeight>
    <spp>128</spp>
    <maxDepth>8</maxDepth>
    <integrator>path</integrator>
    <filter type="gaussian"/>
  </renderSettings>
  <environment type="image" path="studio.exr" scale="0.6">
    <rotate axis="z" angle="20"/>
  </environment>
  <camera>
    <pos x="0" y="-7" z="2.2"/>
    <lookAt x="0" y="0" z="0.8"/>
    <up x="0" y="0" z="1"/>
    <angle>32</angle>
  </camera>
  <materials>
    <mat type="diffuse" name="floor"><color r="0.45" g="0.45" b="0.45"/></mat>
    <mat type="phong" name="redPlastic">
      <color r="0.6" g="0.06" b="0.04"/><specularColor r="0.4" g="0.4" b="0.4"/>
      <exponent>300</exponent>
    </mat>
    <mat type="glass" name="glass"><ior>1.5</ior></mat>
    <mat type="perfectSpecular" name="chrome"><color r="0.9" g="0.9" b="0.9"/></mat>
  </materials>
  <objects>
    <obj name="floor"><prim name="floor"/></obj>
    <obj name="plastic">
      <translate x="-2.3" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="redPlastic"/>
    </obj>
    <obj name="glass">
      <translate x="0" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="glass"/>
    </obj>
    <obj name="chrome">
      <translate x="2.3" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="chrome"/>
    </obj>
  </objects>
</scene>
