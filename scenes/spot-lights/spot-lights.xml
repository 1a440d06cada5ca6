<?xml version="1.0" encoding="utf-8"?>
<!--
  A stage lit by three coloured spot lamps (two with Mitsuba's linear falloff, one with
  Blender's blend) and a dim point lamp; nothing else emits. Z up, metres. Regenerate the
  meshes with scenes/generate_examples.py.
-->
<scene version="2">
  <mesh name="stage" path="stage.obj" material="stage"/>
  <mesh name="block" path="block.obj" material="block"/>
  <mesh name="sphere" path="sphere.ply"/>
  <renderSettings>
    <imageWidth>640</imageWidth>
    <imageHeight>400</imageHeight>
    <spp>128</spp>
    <maxDepth>6</maxDepth>
    <integrator>path</integrator>
    <filter type="gaussian"/>
  </renderSettings>
  <camera>
    <pos x="0" y="-8" z="2.5"/>
    <lookAt x="0" y="0" z="0.8"/>
    <up x="0" y="0" z="1"/>
    <angle>40</angle>
  </camera>
  <lights>
    <light type="spot" name="warm">
      <position x="-3" y="-2" z="3.5"/><target x="-1" y="0" z="0.7"/>
      <intensity r="60" g="42" b="22"/><cutoffAngle>18</cutoffAngle><beamWidth>12</beamWidth>
    </light>
    <light type="spot" name="cool">
      <position x="3" y="-2.5" z="3"/><target x="1.1" y="0.3" z="0.5"/>
      <intensity r="18" g="30" b="60"/><cutoffAngle>22</cutoffAngle><beamWidth>8</beamWidth>
    </light>
    <light type="spot" name="back">
      <position x="0" y="2.5" z="3.8"/><direction x="0" y="-0.2" z="-1"/>
      <intensity r="40" g="40" b="40"/><cutoffAngle>35</cutoffAngle><blend>0.3</blend>
    </light>
    <light type="point" name="fill">
      <position x="0" y="-5" z="3"/><intensity r="1.5" g="1.5" b="1.6"/>
    </light>
  </lights>
  <materials>
    <mat type="diffuse" name="stage"><color r="0.6" g="0.6" b="0.6"/></mat>
    <mat type="orenNayar" name="block"><color r="0.7" g="0.65" b="0.6"/><sigma>0.4</sigma></mat>
    <mat type="phong" name="ball">
      <color r="0.7" g="0.7" b="0.7"/><specularColor r="0.25" g="0.25" b="0.25"/>
      <exponent>80</exponent>
    </mat>
  </materials>
  <objects>
    <obj name="stage"><prim name="stage"/></obj>
    <obj name="block"><prim name="block"/></obj>
    <obj name="ball">
      <translate x="-1" y="0" z="0.7"/><scale value="0.7"/>
      <prim name="sphere" material="ball"/>
    </obj>
  </objects>
</scene>
