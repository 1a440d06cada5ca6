<?xml version="1.0" encoding="utf-8"?>
<!--
  A room lit only through a 6 cm gap in a partition: the light hangs behind it, so light
  sampling from the camera's side of the room is always occluded and every path to the light
  passes the gap. Light paths pour through it. Regenerate the meshes with
  scenes/generate_examples.py. Metres, y up.
-->
<scene version="2">
  <mesh name="room" path="room.obj" material="white"/>
  <mesh name="partition" path="partition.obj" material="white"/>
  <mesh name="light" path="light.obj" material="light"/>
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
    <pos x="-1.8" y="1.4" z="-1.8"/>
    <lookAt x="0.9" y="0.9" z="0.4"/>
    <up x="0" y="1" z="0"/>
    <angle>60</angle>
  </camera>
  <materials>
    <mat><type>diffuse</type><name>white</name><color r="0.75" g="0.75" b="0.72"/></mat>
    <mat><type>emitter</type><name>light</name><radiance r="200" g="186" b="160"/></mat>
  </materials>
  <objects>
    <obj name="room"><prim name="room" type="mesh"/></obj>
    <obj name="partition"><prim name="partition" type="mesh"/></obj>
    <obj name="light"><prim name="light" type="mesh"/></obj>
  </objects>
</scene>
