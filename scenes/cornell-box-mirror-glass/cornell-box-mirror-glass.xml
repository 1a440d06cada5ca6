<?xml version="1.0" encoding="utf-8"?>
<!--
  The Cornell box with a mirror sphere where the tall block stood and a glass sphere where the
  short block stood (as in Jensen's photon mapping images): caustics and specular paths
  (L S* D E). The room is in OBJ files (quads); both spheres are one binary PLY unit sphere,
  placed twice by transforms. Regenerate the meshes with scenes/generate_examples.py.
  Metres, y up.
-->
<scene version="2">
  <mesh name="walls" path="walls.obj" material="white"/>
  <mesh name="redWall" path="red-wall.obj" material="red"/>
  <mesh name="greenWall" path="green-wall.obj" material="green"/>
  <mesh name="light" path="light.obj" material="light"/>
  <mesh name="sphere" path="sphere.ply" material="mirror"/>
  <renderSettings>
    <imageWidth>512</imageWidth>
    <imageHeight>512</imageHeight>
    <spp>1024</spp>
    <sspp>8</sspp>
    <maxDepth>16</maxDepth>
    <integrator>path</integrator>
    <filter type="gauss"/>
  </renderSettings>
  <environment><type>black</type></environment>
  <camera>
    <type>pinhole</type>
    <pos x="0.278" y="0.273" z="-0.8"/>
    <lookAt x="0.278" y="0.273" z="0"/>
    <up x="0" y="1" z="0"/>
    <angle>39.3077</angle>
  </camera>
  <materials>
    <mat><type>diffuse</type><name>white</name><color r="0.725" g="0.71" b="0.68"/></mat>
    <mat><type>diffuse</type><name>red</name><color r="0.63" g="0.065" b="0.05"/></mat>
    <mat><type>diffuse</type><name>green</name><color r="0.14" g="0.45" b="0.091"/></mat>
    <mat>
      <type>emitter</type>
      <name>light</name>
      <radiance r="18.387" g="13.9873" b="6.75357"/>
    </mat>
    <mat><type>perfectSpecular</type><name>mirror</name><color r="0.95" g="0.95" b="0.95"/></mat>
    <mat>
      <type>glass</type>
      <name>glass</name>
      <color r="1" g="1" b="1"/>
      <ior>1.5</ior>
    </mat>
  </materials>
  <objects>
    <obj name="walls"><prim name="walls" type="mesh"/></obj>
    <obj name="redWall"><prim name="redWall" type="mesh"/></obj>
    <obj name="greenWall"><prim name="greenWall" type="mesh"/></obj>
    <obj name="light"><prim name="light" type="mesh"/></obj>
    <obj name="mirrorSphere">
      <!-- T @ S: scaled to a 100 mm radius first, then moved to stand on the floor. -->
      <translate x="0.3685" y="0.1" z="0.3513"/>
      <scale value="0.1"/>
      <prim name="sphere" type="mesh"/>
    </obj>
    <obj name="glassSphere">
      <translate x="0.1855" y="0.0826" z="0.169"/>
      <scale value="0.0825"/>
      <!-- The per-object material= overrides the mesh's default (mirror). -->
      <prim name="sphere" type="mesh" material="glass"/>
    </obj>
  </objects>
</scene>
