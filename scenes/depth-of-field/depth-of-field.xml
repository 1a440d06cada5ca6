<?xml version="1.0" encoding="utf-8"?>
<!--
  Depth of field: a thin-lens camera focused on the second of five spheres placed from near to
  far, one mesh (sphere.bmsh) instanced five times with different materials. Z up, as Blender
  writes scenes; metres. Regenerate the meshes with scenes/generate_examples.py.
  Material type and name are written as attributes here (version 2 allows both forms).
-->
<scene version="2">
  <mesh name="ground" path="ground.ply" material="ground"/>
  <mesh name="sphere" path="sphere.bmsh"/>
  <mesh name="light" path="light.bmsh" material="light"/>
  <renderSettings>
    <imageWidth>640</imageWidth>
    <imageHeight>480</imageHeight>
    <spp>256</spp>
    <sspp>4</sspp>
    <maxDepth>8</maxDepth>
    <integrator>path</integrator>
    <filter type="blackman-harris" radius="2"/>
    <seed>7</seed>
  </renderSettings>
  <environment>
    <type>constant</type>
    <color r="0.05" g="0.06" b="0.09"/>
  </environment>
  <camera>
    <type>thinlens</type>
    <pos x="0" y="-6" z="1"/>
    <lookAt x="-0.5" y="0" z="0.5"/>
    <up x="0" y="0" z="1"/>
    <angle>35</angle>
    <!-- the distance from pos to the in-focus sphere at (-0.5, 0, 0.5) -->
    <focusDistance>6.04</focusDistance>
    <focalLength>0.1</focalLength>
    <fstop>1.0</fstop>
  </camera>
  <materials>
    <mat type="diffuse" name="grey"><color r="0.5" g="0.5" b="0.5"/></mat>
    <mat type="orenNayar" name="rough"><color r="0.45" g="0.42" b="0.38"/><sigma>0.5</sigma></mat>
    <mat type="mix" name="ground"><a>grey</a><b>rough</b><ratio>0.5</ratio></mat>
    <mat type="emitter" name="light"><radiance r="12" g="11" b="10"/></mat>
    <mat type="phong" name="redPlastic">
      <color r="0.7" g="0.08" b="0.05"/>
      <specularColor r="0.5" g="0.5" b="0.5"/>
      <exponent>200</exponent>
      <ior>1.5</ior>
    </mat>
    <mat type="specular" name="blueCoat">
      <color r="0.1" g="0.2" b="0.6"/>
      <specularColor r="1" g="1" b="1"/>
      <ior>1.6</ior>
    </mat>
    <mat type="phong" name="gold">
      <color r="0" g="0" b="0"/>
      <specularColor r="1.0" g="0.78" b="0.34"/>
      <exponent>400</exponent>
      <specularReflection>true</specularReflection>
    </mat>
    <mat type="orenNayar" name="clay"><color r="0.6" g="0.45" b="0.3"/><sigma>0.8</sigma></mat>
    <mat type="perfectSpecular" name="chrome"><color r="0.9" g="0.9" b="0.9"/></mat>
    <mat type="fresnelMix" name="varnish"><a>chrome</a><b>clay</b><ior>1.5</ior></mat>
  </materials>
  <objects>
    <obj name="ground"><prim name="ground" type="mesh"/></obj>
    <obj name="light">
      <translate x="0" y="1" z="4"/>
      <rotate axis="x" angle="-15"/>
      <scale value="1.5"/>
      <prim name="light" type="mesh"/>
    </obj>
    <obj name="near">
      <translate x="-1.6" y="-3" z="0.5"/>
      <scale value="0.5"/>
      <prim name="sphere" type="mesh" material="redPlastic"/>
    </obj>
    <obj name="inFocus">
      <translate x="-0.5" y="0" z="0.5"/>
      <scale value="0.5"/>
      <prim name="sphere" type="mesh" material="blueCoat"/>
    </obj>
    <obj name="middle">
      <translate x="0.7" y="3" z="0.5"/>
      <scale value="0.5"/>
      <prim name="sphere" type="mesh" material="gold"/>
    </obj>
    <obj name="far">
      <translate x="2.0" y="6" z="0.5"/>
      <scale value="0.5"/>
      <prim name="sphere" type="mesh" material="clay"/>
    </obj>
    <obj name="farthest">
      <!-- the same placement written as one row-major matrix, as the Blender exporter does -->
      <matrix values="0.5 0 0 3.4  0 0.5 0 10  0 0 0.5 0.5  0 0 0 1"/>
      <prim name="sphere" type="mesh" material="varnish"/>
    </obj>
  </objects>
</scene>
