<?xml version="1.0" encoding="utf-8"?>
<!--
  Textures and microfacet materials under the studio map: a tiled floor (colour, tangent-space
  normal map) under a rough plastic coat, a wooden sphere, a rough gold sphere whose roughness
  follows the tiles' roughness map, and a rough glass sphere. Z up, metres.
  Regenerate the textures, the map and the meshes with scenes/generate_examples.py.
-->
<scene version="2">
  <mesh name="floor" path="floor.ply" material="tiles"/>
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
  <textures>
    <texture type="image" name="tiles" path="tiles.png"/>
    <texture type="image" name="tiles-normal" path="tiles-normal.png" colorSpace="linear"/>
    <texture type="image" name="tiles-roughness" path="tiles-roughness.png" colorSpace="linear">
      <scaleU>2</scaleU><scaleV>1</scaleV>
    </texture>
    <texture type="image" name="wood" path="wood.png"/>
  </textures>
  <materials>
    <mat type="roughplastic" name="glazed">
      <diffuseReflectance texture="tiles"/><alpha>0.08</alpha><distribution>ggx</distribution>
    </mat>
    <mat type="normalmap" name="tiles"><material>glazed</material><normals texture="tiles-normal"/></mat>
    <mat type="diffuse" name="wood"><color texture="wood"/></mat>
    <mat type="roughconductor" name="gold">
      <material>Au</material><distribution>ggx</distribution><alpha texture="tiles-roughness"/>
    </mat>
    <mat type="roughdielectric" name="frosted">
      <ior>1.5</ior><distribution>ggx</distribution><alpha>0.12</alpha>
    </mat>
  </materials>
  <objects>
    <obj name="floor"><prim name="floor"/></obj>
    <obj name="wood">
      <translate x="-2.3" y="0" z="0.8"/><rotate axis="z" angle="-60"/><scale value="0.8"/>
      <prim name="sphere" material="wood"/>
    </obj>
    <obj name="glass">
      <translate x="0" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="frosted"/>
    </obj>
    <obj name="gold">
      <translate x="2.3" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="gold"/>
    </obj>
  </objects>
</scene>
