<?xml version="1.0" encoding="utf-8"?>
<!--
  A glass sphere on a diffuse floor under a small, bright light. The caustic the sphere focuses
  on the floor is light -> glass -> glass -> floor -> camera (L S S D E): camera paths find it
  only when a bounce off the floor happens to refract through the sphere onto the tiny light,
  light paths find it at once. Regenerate the meshes with scenes/generate_examples.py. Metres,
  y up.
-->
<scene version="2">
  <mesh name="floor" path="floor.obj" material="white"/>
  <mesh name="light" path="light.obj" material="light"/>
  <mesh name="sphere" path="sphere.ply" material="glass"/>
  <renderSettings>
    <imageWidth>512</imageWidth>
    <imageHeight>384</imageHeight>
    <spp>256</spp>
    <sspp>8</sspp>
    <maxDepth>12</maxDepth>
    <integrator>bidir</integrator>
    <filter type="gauss"/>
  </renderSettings>
  <environment><type>black</type></environment>
  <camera>
    <type>pinhole</type>
    <pos x="0.4" y="1.7" z="-3.6"/>
    <lookAt x="0.5" y="0.3" z="0.2"/>
    <up x="0" y="1" z="0"/>
    <angle>40</angle>
  </camera>
  <materials>
    <mat><type>diffuse</type><name>white</name><color r="0.8" g="0.8" b="0.8"/></mat>
    <mat><type>emitter</type><name>light</name><radiance r="3000" g="2800" b="2400"/></mat>
    <mat><type>glass</type><name>glass</name><color r="1" g="1" b="1"/><ior>1.5</ior></mat>
  </materials>
  <objects>
    <obj name="floor"><prim name="floor" type="mesh"/></obj>
    <obj name="light"><prim name="light" type="mesh"/></obj>
    <obj name="sphere">
      <translate x="0" y="0.5" z="0"/>
      <scale value="0.5"/>
      <prim name="sphere" type="mesh"/>
    </obj>
  </objects>
</scene>
