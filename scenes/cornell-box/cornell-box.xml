<?xml version="1.0" encoding="utf-8"?>
<!--
  The Cornell box: Cornell University's measured room (white, red and green diffuse walls,
  a short and a tall block, an area light under the ceiling), in metres, y up.
  Geometry: cornell-box.msh (regenerate with scenes/generate_examples.py).
  Colours and light radiance are RGB fits of the measured spectra (as in Mitsuba's version).
-->
<scene version="2">
  <geometryFile path="cornell-box.msh"/>
  <renderSettings>
    <imageWidth>512</imageWidth>
    <imageHeight>512</imageHeight>
    <resolutionPercentage>100</resolutionPercentage>
    <spp>256</spp>
    <sspp>4</sspp>
    <threads>0</threads>
    <maxDepth>8</maxDepth>
    <renderingType>progressive</renderingType>
    <integrator>path</integrator>
    <filter type="gauss"/>
    <seed>0</seed>
  </renderSettings>
  <environment><type>black</type></environment>
  <camera>
    <type>pinhole</type>
    <pos x="0.278" y="0.273" z="-0.8"/>
    <lookAt x="0.278" y="0.273" z="0"/>
    <up x="0" y="1" z="0"/>
    <!-- 35 mm lens on a 25 mm film: 2 atan(12.5 / 35) -->
    <angle>39.3077</angle>
  </camera>
  <materials>
    <mat>
      <type>diffuse</type>
      <name>white</name>
      <color r="0.725" g="0.71" b="0.68"/>
    </mat>
    <mat>
      <type>diffuse</type>
      <name>red</name>
      <color r="0.63" g="0.065" b="0.05"/>
    </mat>
    <mat>
      <type>diffuse</type>
      <name>green</name>
      <color r="0.14" g="0.45" b="0.091"/>
    </mat>
    <mat>
      <type>emitter</type>
      <name>light</name>
      <radiance r="18.387" g="13.9873" b="6.75357"/>
    </mat>
  </materials>
  <objects>
    <!-- Each mesh's material is the material= of its <mesh> in cornell-box.msh. -->
    <obj name="walls"><prim name="walls" type="mesh"/></obj>
    <obj name="redWall"><prim name="redWall" type="mesh"/></obj>
    <obj name="greenWall"><prim name="greenWall" type="mesh"/></obj>
    <obj name="shortBlock"><prim name="shortBlock" type="mesh"/></obj>
    <obj name="tallBlock"><prim name="tallBlock" type="mesh"/></obj>
    <obj name="light"><prim name="light" type="mesh"/></obj>
  </objects>
</scene>
