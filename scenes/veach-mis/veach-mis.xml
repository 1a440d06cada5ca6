<?xml version="1.0" encoding="utf-8"?>
<!--
  Veach's multiple importance sampling test (thesis, figure 9.2): four glossy metal plates, from
  rough (front) to sharp (back), reflecting four lights of equal power, from large to small.
  Light sampling wins on rough plates and small lights, BSDF sampling on sharp plates and large
  lights; only their combination is good everywhere. Regenerate the meshes with
  scenes/generate_examples.py. Metres, y up.
-->
<scene version="2">
  <mesh name="plate0" path="plate0.obj" material="glossy0"/>
  <mesh name="plate1" path="plate1.obj" material="glossy1"/>
  <mesh name="plate2" path="plate2.obj" material="glossy2"/>
  <mesh name="plate3" path="plate3.obj" material="glossy3"/>
  <mesh name="light0" path="light0.obj" material="light0"/>
  <mesh name="light1" path="light1.obj" material="light1"/>
  <mesh name="light2" path="light2.obj" material="light2"/>
  <mesh name="light3" path="light3.obj" material="light3"/>
  <mesh name="backdrop" path="backdrop.obj" material="grey"/>
  <renderSettings>
    <imageWidth>512</imageWidth>
    <imageHeight>384</imageHeight>
    <spp>256</spp>
    <sspp>8</sspp>
    <maxDepth>6</maxDepth>
    <integrator>path</integrator>
    <filter type="gauss"/>
  </renderSettings>
  <environment><type>black</type></environment>
  <camera>
    <type>pinhole</type>
    <pos x="0" y="2" z="6"/>
    <lookAt x="0" y="0.7" z="0"/>
    <up x="0" y="1" z="0"/>
    <angle>35</angle>
  </camera>
  <materials>
    <mat><type>phong</type><name>glossy0</name><specularColor r="0.8" g="0.8" b="0.8"/><exponent>20</exponent><specularReflection>true</specularReflection></mat>
    <mat><type>phong</type><name>glossy1</name><specularColor r="0.8" g="0.8" b="0.8"/><exponent>100</exponent><specularReflection>true</specularReflection></mat>
    <mat><type>phong</type><name>glossy2</name><specularColor r="0.8" g="0.8" b="0.8"/><exponent>1000</exponent><specularReflection>true</specularReflection></mat>
    <mat><type>phong</type><name>glossy3</name><specularColor r="0.8" g="0.8" b="0.8"/><exponent>10000</exponent><specularReflection>true</specularReflection></mat>
    <mat><type>emitter</type><name>light0</name><radiance r="4" g="2.4" b="2"/></mat>
    <mat><type>emitter</type><name>light1</name><radiance r="21.6" g="36" b="21.6"/></mat>
    <mat><type>emitter</type><name>light2</name><radiance r="240" g="280" b="400"/></mat>
    <mat><type>emitter</type><name>light3</name><radiance r="3600" g="3600" b="2160"/></mat>
    <mat><type>diffuse</type><name>grey</name><color r="0.2" g="0.2" b="0.2"/></mat>
  </materials>
  <objects>
    <obj name="plate0"><prim name="plate0" type="mesh"/></obj>
    <obj name="plate1"><prim name="plate1" type="mesh"/></obj>
    <obj name="plate2"><prim name="plate2" type="mesh"/></obj>
    <obj name="plate3"><prim name="plate3" type="mesh"/></obj>
    <obj name="light0"><prim name="light0" type="mesh"/></obj>
    <obj name="light1"><prim name="light1" type="mesh"/></obj>
    <obj name="light2"><prim name="light2" type="mesh"/></obj>
    <obj name="light3"><prim name="light3" type="mesh"/></obj>
    <obj name="backdrop"><prim name="backdrop" type="mesh"/></obj>
  </objects>
</scene>
