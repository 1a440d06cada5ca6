<?xml version="1.0" encoding="utf-8"?>
<!--
  A room lit by 120 small ceiling panels of different colours, each an area light:
  the scene the light BVH is measured on (the lights benchmark of bench/). Written by
  scenes/generate_examples.py; z up, metres.
-->
<scene version="2">
  <mesh name="room" path="room.obj" material="wall"/>
  <mesh name="blocks" path="blocks.obj" material="block"/>
  <mesh name="panel" path="panel.obj"/>
  <renderSettings>
    <imageWidth>480</imageWidth>
    <imageHeight>360</imageHeight>
    <spp>64</spp>
    <maxDepth>6</maxDepth>
    <integrator>path</integrator>
    <filter type="gaussian"/>
  </renderSettings>
  <camera>
    <pos x="0" y="-4.8" z="1.6"/>
    <lookAt x="0" y="0" z="1.2"/>
    <up x="0" y="0" z="1"/>
    <angle>65</angle>
  </camera>
  <materials>
    <mat type="diffuse" name="wall"><color r="0.7" g="0.7" b="0.68"/></mat>
    <mat type="phong" name="block">
      <color r="0.5" g="0.3" b="0.2"/><specularColor r="0.3" g="0.3" b="0.3"/>
      <exponent>40</exponent>
    </mat>
    <mat type="emitter" name="panel0"><radiance r="7.00" g="9.18" b="8.21"/></mat>
    <mat type="emitter" name="panel1"><radiance r="3.80" g="4.40" b="8.99"/></mat>
    <mat type="emitter" name="panel2"><radiance r="2.04" g="8.57" b="8.38"/></mat>
    <mat type="emitter" name="panel3"><radiance r="5.74" g="4.42" b="4.23"/></mat>
    <mat type="emitter" name="panel4"><radiance r="4.04" g="5.56" b="6.04"/></mat>
    <mat type="emitter" name="panel5"><radiance r="6.43" g="9.96" b="8.34"/></mat>
    <mat type="emitter" name="panel6"><radiance r="6.98" g="9.91" b="3.72"/></mat>
    <mat type="emitter" name="panel7"><radiance r="3.28" g="6.90" b="2.35"/></mat>
    <mat type="emitter" name="panel8"><radiance r="2.29" g="6.12" b="5.73"/></mat>
    <mat type="emitter" name="panel9"><radiance r="9.34" g="7.03" b="6.11"/></mat>
    <mat type="emitter" name="panel10"><radiance r="5.97" g="3.98" b="2.09"/></mat>
    <mat type="emitter" name="panel11"><radiance r="3.54" g="7.54" b="3.60"/></mat>
    <mat type="emitter" name="panel12"><radiance r="4.96" g="2.03" b="8.64"/></mat>
    <mat type="emitter" name="panel13"><radiance r="3.24" g="4.14" b="9.04"/></mat>
    <mat type="emitter" name="panel14"><radiance r="6.08" g="8.78" b="7.12"/></mat>
    <mat type="emitter" name="panel15"><radiance r="7.93" g="2.73" b="6.33"/></mat>
    <mat type="emitter" name="panel16"><radiance r="6.06" g="8.97" b="4.89"/></mat>
    <mat type="emitter" name="panel17"><radiance r="6.79" g="2.47" b="5.10"/></mat>
    <mat type="emitter" name="panel18"><radiance r="4.58" g="3.20" b="8.53"/></mat>
    <mat type="emitter" name="panel19"><radiance r="5.04" g="9.83" b="6.72"/></mat>
    <mat type="emitter" name="panel20"><radiance r="6.84" g="7.10" b="7.41"/></mat>
    <mat type="emitter" name="panel21"><radiance r="3.21" g="5.52" b="3.92"/></mat>
    <mat type="emitter" name="panel22"><radiance r="5.22" g="2.77" b="9.74"/></mat>
    <mat type="emitter" name="panel23"><radiance r="3.72" g="7.37" b="4.40"/></mat>
    <mat type="emitter" name="panel24"><radiance r="8.99" g="7.30" b="3.05"/></mat>
    <mat type="emitter" name="panel25"><radiance r="8.76" g="9.56" b="9.23"/></mat>
    <mat type="emitter" name="panel26"><radiance r="6.56" g="3.16" b="3.54"/></mat>
    <mat type="emitter" name="panel27"><radiance r="9.42" g="6.42" b="3.44"/></mat>
    <mat type="emitter" name="panel28"><radiance r="9.07" g="7.13" b="6.56"/></mat>
    <mat type="emitter" name="panel29"><radiance r="5.01" g="5.29" b="3.92"/></mat>
    <mat type="emitter" name="panel30"><radiance r="2.30" g="9.01" b="5.74"/></mat>
    <mat type="emitter" name="panel31"><radiance r="6.38" g="4.58" b="8.01"/></mat>
    <mat type="emitter" name="panel32"><radiance r="2.20" g="4.98" b="2.24"/></mat>
    <mat type="emitter" name="panel33"><radiance r="2.98" g="9.74" b="7.26"/></mat>
    <mat type="emitter" name="panel34"><radiance r="5.43" g="6.19" b="8.98"/></mat>
    <mat type="emitter" name="panel35"><radiance r="4.75" g="6.72" b="7.47"/></mat>
    <mat type="emitter" name="panel36"><radiance r="4.84" g="6.15" b="8.12"/></mat>
    <mat type="emitter" name="panel37"><radiance r="9.27" g="3.21" b="9.47"/></mat>
    <mat type="emitter" name="panel38"><radiance r="2.04" g="8.02" b="8.48"/></mat>
    <mat type="emitter" name="panel39"><radiance r="3.09" g="5.35" b="8.52"/></mat>
    <mat type="emitter" name="panel40"><radiance r="2.11" g="7.03" b="8.34"/></mat>
    <mat type="emitter" name="panel41"><radiance r="6.10" g="7.81" b="3.81"/></mat>
    <mat type="emitter" name="panel42"><radiance r="3.59" g="4.91" b="3.44"/></mat>
    <mat type="emitter" name="panel43"><radiance r="4.77" g="9.58" b="6.59"/></mat>
    <mat type="emitter" name="panel44"><radiance r="4.72" g="4.17" b="9.62"/></mat>
    <mat type="emitter" name="panel45"><radiance r="5.56" g="9.84" b="6.12"/></mat>
    <mat type="emitter" name="panel46"><radiance r="6.17" g="9.17" b="7.94"/></mat>
    <mat type="emitter" name="panel47"><radiance r="6.65" g="5.41" b="9.03"/></mat>
    <mat type="emitter" name="panel48"><radiance r="5.29" g="9.38" b="2.55"/></mat>
    <mat type="emitter" name="panel49"><radiance r="5.44" g="6.16" b="9.61"/></mat>
    <mat type="emitter" name="panel50"><radiance r="4.01" g="8.45" b="7.41"/></mat>
    <mat type="emitter" name="panel51"><radiance r="7.74" g="7.04" b="9.77"/></mat>
    <mat type="emitter" name="panel52"><radiance r="4.66" g="5.19" b="3.62"/></mat>
    <mat type="emitter" name="panel53"><radiance r="2.41" g="3.70" b="9.32"/></mat>
    <mat type="emitter" name="panel54"><radiance r="8.72" g="2.90" b="6.83"/></mat>
    <mat type="emitter" name="panel55"><radiance r="5.83" g="6.76" b="7.27"/></mat>
    <mat type="emitter" name="panel56"><radiance r="4.45" g="9.69" b="5.73"/></mat>
    <mat type="emitter" name="panel57"><radiance r="7.02" g="7.08" b="3.47"/></mat>
    <mat type="emitter" name="panel58"><radiance r="2.49" g="5.29" b="8.11"/></mat>
    <mat type="emitter" name="panel59"><radiance r="8.52" g="7.84" b="2.91"/></mat>
    <mat type="emitter" name="panel60"><radiance r="9.31" g="8.42" b="9.02"/></mat>
    <mat type="emitter" name="panel61"><radiance r="6.19" g="9.33" b="2.37"/></mat>
    <mat type="emitter" name="panel62"><radiance r="2.24" g="2.16" b="4.02"/></mat>
    <mat type="emitter" name="panel63"><radiance r="3.99" g="3.50" b="6.54"/></mat>
    <mat type="emitter" name="panel64"><radiance r="2.31" g="6.72" b="3.33"/></mat>
    <mat type="emitter" name="panel65"><radiance r="7.42" g="2.17" b="4.48"/></mat>
    <mat type="emitter" name="panel66"><radiance r="9.51" g="6.31" b="8.49"/></mat>
    <mat type="emitter" name="panel67"><radiance r="7.26" g="6.89" b="3.53"/></mat>
    <mat type="emitter" name="panel68"><radiance r="6.60" g="2.32" b="8.41"/></mat>
    <mat type="emitter" name="panel69"><radiance r="9.68" g="8.83" b="2.41"/></mat>
    <mat type="emitter" name="panel70"><radiance r="4.71" g="4.54" b="2.90"/></mat>
    <mat type="emitter" name="panel71"><radiance r="7.01" g="8.38" b="4.51"/></mat>
    <mat type="emitter" name="panel72"><radiance r="8.90" g="8.38" b="3.03"/></mat>
    <mat type="emitter" name="panel73"><radiance r="8.13" g="9.06" b="3.58"/></mat>
    <mat type="emitter" name="panel74"><radiance r="6.59" g="7.11" b="6.87"/></mat>
    <mat type="emitter" name="panel75"><radiance r="2.77" g="7.29" b="7.06"/></mat>
    <mat type="emitter" name="panel76"><radiance r="8.59" g="8.43" b="4.62"/></mat>
    <mat type="emitter" name="panel77"><radiance r="7.78" g="8.94" b="9.14"/></mat>
    <mat type="emitter" name="panel78"><radiance r="3.29" g="2.21" b="7.21"/></mat>
    <mat type="emitter" name="panel79"><radiance r="3.72" g="6.51" b="9.56"/></mat>
    <mat type="emitter" name="panel80"><radiance r="5.03" g="4.02" b="5.65"/></mat>
    <mat type="emitter" name="panel81"><radiance r="7.26" g="2.81" b="5.04"/></mat>
    <mat type="emitter" name="panel82"><radiance r="3.07" g="7.30" b="8.64"/></mat>
    <mat type="emitter" name="panel83"><radiance r="5.01" g="4.97" b="6.32"/></mat>
    <mat type="emitter" name="panel84"><radiance r="3.72" g="3.98" b="4.64"/></mat>
    <mat type="emitter" name="panel85"><radiance r="5.66" g="2.65" b="8.02"/></mat>
    <mat type="emitter" name="panel86"><radiance r="6.63" g="4.40" b="2.62"/></mat>
    <mat type="emitter" name="panel87"><radiance r="8.11" g="3.05" b="3.07"/></mat>
    <mat type="emitter" name="panel88"><radiance r="3.05" g="2.65" b="9.25"/></mat>
    <mat type="emitter" name="panel89"><radiance r="4.15" g="4.45" b="8.66"/></mat>
    <mat type="emitter" name="panel90"><radiance r="6.96" g="3.50" b="5.48"/></mat>
    <mat type="emitter" name="panel91"><radiance r="9.07" g="5.00" b="7.69"/></mat>
    <mat type="emitter" name="panel92"><radiance r="2.77" g="7.82" b="8.21"/></mat>
    <mat type="emitter" name="panel93"><radiance r="8.61" g="7.39" b="4.97"/></mat>
    <mat type="emitter" name="panel94"><radiance r="2.51" g="6.15" b="8.06"/></mat>
    <mat type="emitter" name="panel95"><radiance r="3.53" g="4.13" b="6.29"/></mat>
    <mat type="emitter" name="panel96"><radiance r="7.99" g="9.17" b="3.01"/></mat>
    <mat type="emitter" name="panel97"><radiance r="3.47" g="8.40" b="7.16"/></mat>
    <mat type="emitter" name="panel98"><radiance r="7.77" g="9.97" b="9.51"/></mat>
    <mat type="emitter" name="panel99"><radiance r="8.74" g="8.22" b="5.16"/></mat>
    <mat type="emitter" name="panel100"><radiance r="7.13" g="3.48" b="8.08"/></mat>
    <mat type="emitter" name="panel101"><radiance r="8.06" g="7.77" b="5.56"/></mat>
    <mat type="emitter" name="panel102"><radiance r="5.03" g="5.36" b="2.27"/></mat>
    <mat type="emitter" name="panel103"><radiance r="8.75" g="6.34" b="5.10"/></mat>
    <mat type="emitter" name="panel104"><radiance r="6.38" g="7.77" b="5.05"/></mat>
    <mat type="emitter" name="panel105"><radiance r="8.65" g="9.36" b="5.10"/></mat>
    <mat type="emitter" name="panel106"><radiance r="3.10" g="8.08" b="9.94"/></mat>
    <mat type="emitter" name="panel107"><radiance r="3.18" g="7.70" b="8.60"/></mat>
    <mat type="emitter" name="panel108"><radiance r="9.36" g="2.99" b="2.73"/></mat>
    <mat type="emitter" name="panel109"><radiance r="9.90" g="2.93" b="3.41"/></mat>
    <mat type="emitter" name="panel110"><radiance r="6.60" g="5.57" b="8.00"/></mat>
    <mat type="emitter" name="panel111"><radiance r="3.52" g="9.32" b="3.74"/></mat>
    <mat type="emitter" name="panel112"><radiance r="8.15" g="2.54" b="5.79"/></mat>
    <mat type="emitter" name="panel113"><radiance r="2.26" g="4.51" b="4.50"/></mat>
    <mat type="emitter" name="panel114"><radiance r="7.76" g="5.64" b="2.45"/></mat>
    <mat type="emitter" name="panel115"><radiance r="9.96" g="9.11" b="9.33"/></mat>
    <mat type="emitter" name="panel116"><radiance r="3.97" g="5.15" b="3.82"/></mat>
    <mat type="emitter" name="panel117"><radiance r="3.00" g="2.26" b="6.03"/></mat>
    <mat type="emitter" name="panel118"><radiance r="2.99" g="3.41" b="8.88"/></mat>
    <mat type="emitter" name="panel119"><radiance r="5.87" g="3.47" b="7.36"/></mat>
  </materials>
  <objects>
    <obj name="room"><prim name="room"/></obj>
    <obj name="blocks"><prim name="blocks"/></obj>
    <obj name="panel0"><translate x="-5.500" y="-4.500" z="2.99"/><prim name="panel" material="panel0"/></obj>
    <obj name="panel1"><translate x="-4.500" y="-4.500" z="2.99"/><prim name="panel" material="panel1"/></obj>
    <obj name="panel2"><translate x="-3.500" y="-4.500" z="2.99"/><prim name="panel" material="panel2"/></obj>
    <obj name="panel3"><translate x="-2.500" y="-4.500" z="2.99"/><prim name="panel" material="panel3"/></obj>
    <obj name="panel4"><translate x="-1.500" y="-4.500" z="2.99"/><prim name="panel" material="panel4"/></obj>
    <obj name="panel5"><translate x="-0.500" y="-4.500" z="2.99"/><prim name="panel" material="panel5"/></obj>
    <obj name="panel6"><translate x="0.500" y="-4.500" z="2.99"/><prim name="panel" material="panel6"/></obj>
    <obj name="panel7"><translate x="1.500" y="-4.500" z="2.99"/><prim name="panel" material="panel7"/></obj>
    <obj name="panel8"><translate x="2.500" y="-4.500" z="2.99"/><prim name="panel" material="panel8"/></obj>
    <obj name="panel9"><translate x="3.500" y="-4.500" z="2.99"/><prim name="panel" material="panel9"/></obj>
    <obj name="panel10"><translate x="4.500" y="-4.500" z="2.99"/><prim name="panel" material="panel10"/></obj>
    <obj name="panel11"><translate x="5.500" y="-4.500" z="2.99"/><prim name="panel" material="panel11"/></obj>
    <obj name="panel12"><translate x="-5.500" y="-3.500" z="2.99"/><prim name="panel" material="panel12"/></obj>
    <obj name="panel13"><translate x="-4.500" y="-3.500" z="2.99"/><prim name="panel" material="panel13"/></obj>
    <obj name="panel14"><translate x="-3.500" y="-3.500" z="2.99"/><prim name="panel" material="panel14"/></obj>
    <obj name="panel15"><translate x="-2.500" y="-3.500" z="2.99"/><prim name="panel" material="panel15"/></obj>
    <obj name="panel16"><translate x="-1.500" y="-3.500" z="2.99"/><prim name="panel" material="panel16"/></obj>
    <obj name="panel17"><translate x="-0.500" y="-3.500" z="2.99"/><prim name="panel" material="panel17"/></obj>
    <obj name="panel18"><translate x="0.500" y="-3.500" z="2.99"/><prim name="panel" material="panel18"/></obj>
    <obj name="panel19"><translate x="1.500" y="-3.500" z="2.99"/><prim name="panel" material="panel19"/></obj>
    <obj name="panel20"><translate x="2.500" y="-3.500" z="2.99"/><prim name="panel" material="panel20"/></obj>
    <obj name="panel21"><translate x="3.500" y="-3.500" z="2.99"/><prim name="panel" material="panel21"/></obj>
    <obj name="panel22"><translate x="4.500" y="-3.500" z="2.99"/><prim name="panel" material="panel22"/></obj>
    <obj name="panel23"><translate x="5.500" y="-3.500" z="2.99"/><prim name="panel" material="panel23"/></obj>
    <obj name="panel24"><translate x="-5.500" y="-2.500" z="2.99"/><prim name="panel" material="panel24"/></obj>
    <obj name="panel25"><translate x="-4.500" y="-2.500" z="2.99"/><prim name="panel" material="panel25"/></obj>
    <obj name="panel26"><translate x="-3.500" y="-2.500" z="2.99"/><prim name="panel" material="panel26"/></obj>
    <obj name="panel27"><translate x="-2.500" y="-2.500" z="2.99"/><prim name="panel" material="panel27"/></obj>
    <obj name="panel28"><translate x="-1.500" y="-2.500" z="2.99"/><prim name="panel" material="panel28"/></obj>
    <obj name="panel29"><translate x="-0.500" y="-2.500" z="2.99"/><prim name="panel" material="panel29"/></obj>
    <obj name="panel30"><translate x="0.500" y="-2.500" z="2.99"/><prim name="panel" material="panel30"/></obj>
    <obj name="panel31"><translate x="1.500" y="-2.500" z="2.99"/><prim name="panel" material="panel31"/></obj>
    <obj name="panel32"><translate x="2.500" y="-2.500" z="2.99"/><prim name="panel" material="panel32"/></obj>
    <obj name="panel33"><translate x="3.500" y="-2.500" z="2.99"/><prim name="panel" material="panel33"/></obj>
    <obj name="panel34"><translate x="4.500" y="-2.500" z="2.99"/><prim name="panel" material="panel34"/></obj>
    <obj name="panel35"><translate x="5.500" y="-2.500" z="2.99"/><prim name="panel" material="panel35"/></obj>
    <obj name="panel36"><translate x="-5.500" y="-1.500" z="2.99"/><prim name="panel" material="panel36"/></obj>
    <obj name="panel37"><translate x="-4.500" y="-1.500" z="2.99"/><prim name="panel" material="panel37"/></obj>
    <obj name="panel38"><translate x="-3.500" y="-1.500" z="2.99"/><prim name="panel" material="panel38"/></obj>
    <obj name="panel39"><translate x="-2.500" y="-1.500" z="2.99"/><prim name="panel" material="panel39"/></obj>
    <obj name="panel40"><translate x="-1.500" y="-1.500" z="2.99"/><prim name="panel" material="panel40"/></obj>
    <obj name="panel41"><translate x="-0.500" y="-1.500" z="2.99"/><prim name="panel" material="panel41"/></obj>
    <obj name="panel42"><translate x="0.500" y="-1.500" z="2.99"/><prim name="panel" material="panel42"/></obj>
    <obj name="panel43"><translate x="1.500" y="-1.500" z="2.99"/><prim name="panel" material="panel43"/></obj>
    <obj name="panel44"><translate x="2.500" y="-1.500" z="2.99"/><prim name="panel" material="panel44"/></obj>
    <obj name="panel45"><translate x="3.500" y="-1.500" z="2.99"/><prim name="panel" material="panel45"/></obj>
    <obj name="panel46"><translate x="4.500" y="-1.500" z="2.99"/><prim name="panel" material="panel46"/></obj>
    <obj name="panel47"><translate x="5.500" y="-1.500" z="2.99"/><prim name="panel" material="panel47"/></obj>
    <obj name="panel48"><translate x="-5.500" y="-0.500" z="2.99"/><prim name="panel" material="panel48"/></obj>
    <obj name="panel49"><translate x="-4.500" y="-0.500" z="2.99"/><prim name="panel" material="panel49"/></obj>
    <obj name="panel50"><translate x="-3.500" y="-0.500" z="2.99"/><prim name="panel" material="panel50"/></obj>
    <obj name="panel51"><translate x="-2.500" y="-0.500" z="2.99"/><prim name="panel" material="panel51"/></obj>
    <obj name="panel52"><translate x="-1.500" y="-0.500" z="2.99"/><prim name="panel" material="panel52"/></obj>
    <obj name="panel53"><translate x="-0.500" y="-0.500" z="2.99"/><prim name="panel" material="panel53"/></obj>
    <obj name="panel54"><translate x="0.500" y="-0.500" z="2.99"/><prim name="panel" material="panel54"/></obj>
    <obj name="panel55"><translate x="1.500" y="-0.500" z="2.99"/><prim name="panel" material="panel55"/></obj>
    <obj name="panel56"><translate x="2.500" y="-0.500" z="2.99"/><prim name="panel" material="panel56"/></obj>
    <obj name="panel57"><translate x="3.500" y="-0.500" z="2.99"/><prim name="panel" material="panel57"/></obj>
    <obj name="panel58"><translate x="4.500" y="-0.500" z="2.99"/><prim name="panel" material="panel58"/></obj>
    <obj name="panel59"><translate x="5.500" y="-0.500" z="2.99"/><prim name="panel" material="panel59"/></obj>
    <obj name="panel60"><translate x="-5.500" y="0.500" z="2.99"/><prim name="panel" material="panel60"/></obj>
    <obj name="panel61"><translate x="-4.500" y="0.500" z="2.99"/><prim name="panel" material="panel61"/></obj>
    <obj name="panel62"><translate x="-3.500" y="0.500" z="2.99"/><prim name="panel" material="panel62"/></obj>
    <obj name="panel63"><translate x="-2.500" y="0.500" z="2.99"/><prim name="panel" material="panel63"/></obj>
    <obj name="panel64"><translate x="-1.500" y="0.500" z="2.99"/><prim name="panel" material="panel64"/></obj>
    <obj name="panel65"><translate x="-0.500" y="0.500" z="2.99"/><prim name="panel" material="panel65"/></obj>
    <obj name="panel66"><translate x="0.500" y="0.500" z="2.99"/><prim name="panel" material="panel66"/></obj>
    <obj name="panel67"><translate x="1.500" y="0.500" z="2.99"/><prim name="panel" material="panel67"/></obj>
    <obj name="panel68"><translate x="2.500" y="0.500" z="2.99"/><prim name="panel" material="panel68"/></obj>
    <obj name="panel69"><translate x="3.500" y="0.500" z="2.99"/><prim name="panel" material="panel69"/></obj>
    <obj name="panel70"><translate x="4.500" y="0.500" z="2.99"/><prim name="panel" material="panel70"/></obj>
    <obj name="panel71"><translate x="5.500" y="0.500" z="2.99"/><prim name="panel" material="panel71"/></obj>
    <obj name="panel72"><translate x="-5.500" y="1.500" z="2.99"/><prim name="panel" material="panel72"/></obj>
    <obj name="panel73"><translate x="-4.500" y="1.500" z="2.99"/><prim name="panel" material="panel73"/></obj>
    <obj name="panel74"><translate x="-3.500" y="1.500" z="2.99"/><prim name="panel" material="panel74"/></obj>
    <obj name="panel75"><translate x="-2.500" y="1.500" z="2.99"/><prim name="panel" material="panel75"/></obj>
    <obj name="panel76"><translate x="-1.500" y="1.500" z="2.99"/><prim name="panel" material="panel76"/></obj>
    <obj name="panel77"><translate x="-0.500" y="1.500" z="2.99"/><prim name="panel" material="panel77"/></obj>
    <obj name="panel78"><translate x="0.500" y="1.500" z="2.99"/><prim name="panel" material="panel78"/></obj>
    <obj name="panel79"><translate x="1.500" y="1.500" z="2.99"/><prim name="panel" material="panel79"/></obj>
    <obj name="panel80"><translate x="2.500" y="1.500" z="2.99"/><prim name="panel" material="panel80"/></obj>
    <obj name="panel81"><translate x="3.500" y="1.500" z="2.99"/><prim name="panel" material="panel81"/></obj>
    <obj name="panel82"><translate x="4.500" y="1.500" z="2.99"/><prim name="panel" material="panel82"/></obj>
    <obj name="panel83"><translate x="5.500" y="1.500" z="2.99"/><prim name="panel" material="panel83"/></obj>
    <obj name="panel84"><translate x="-5.500" y="2.500" z="2.99"/><prim name="panel" material="panel84"/></obj>
    <obj name="panel85"><translate x="-4.500" y="2.500" z="2.99"/><prim name="panel" material="panel85"/></obj>
    <obj name="panel86"><translate x="-3.500" y="2.500" z="2.99"/><prim name="panel" material="panel86"/></obj>
    <obj name="panel87"><translate x="-2.500" y="2.500" z="2.99"/><prim name="panel" material="panel87"/></obj>
    <obj name="panel88"><translate x="-1.500" y="2.500" z="2.99"/><prim name="panel" material="panel88"/></obj>
    <obj name="panel89"><translate x="-0.500" y="2.500" z="2.99"/><prim name="panel" material="panel89"/></obj>
    <obj name="panel90"><translate x="0.500" y="2.500" z="2.99"/><prim name="panel" material="panel90"/></obj>
    <obj name="panel91"><translate x="1.500" y="2.500" z="2.99"/><prim name="panel" material="panel91"/></obj>
    <obj name="panel92"><translate x="2.500" y="2.500" z="2.99"/><prim name="panel" material="panel92"/></obj>
    <obj name="panel93"><translate x="3.500" y="2.500" z="2.99"/><prim name="panel" material="panel93"/></obj>
    <obj name="panel94"><translate x="4.500" y="2.500" z="2.99"/><prim name="panel" material="panel94"/></obj>
    <obj name="panel95"><translate x="5.500" y="2.500" z="2.99"/><prim name="panel" material="panel95"/></obj>
    <obj name="panel96"><translate x="-5.500" y="3.500" z="2.99"/><prim name="panel" material="panel96"/></obj>
    <obj name="panel97"><translate x="-4.500" y="3.500" z="2.99"/><prim name="panel" material="panel97"/></obj>
    <obj name="panel98"><translate x="-3.500" y="3.500" z="2.99"/><prim name="panel" material="panel98"/></obj>
    <obj name="panel99"><translate x="-2.500" y="3.500" z="2.99"/><prim name="panel" material="panel99"/></obj>
    <obj name="panel100"><translate x="-1.500" y="3.500" z="2.99"/><prim name="panel" material="panel100"/></obj>
    <obj name="panel101"><translate x="-0.500" y="3.500" z="2.99"/><prim name="panel" material="panel101"/></obj>
    <obj name="panel102"><translate x="0.500" y="3.500" z="2.99"/><prim name="panel" material="panel102"/></obj>
    <obj name="panel103"><translate x="1.500" y="3.500" z="2.99"/><prim name="panel" material="panel103"/></obj>
    <obj name="panel104"><translate x="2.500" y="3.500" z="2.99"/><prim name="panel" material="panel104"/></obj>
    <obj name="panel105"><translate x="3.500" y="3.500" z="2.99"/><prim name="panel" material="panel105"/></obj>
    <obj name="panel106"><translate x="4.500" y="3.500" z="2.99"/><prim name="panel" material="panel106"/></obj>
    <obj name="panel107"><translate x="5.500" y="3.500" z="2.99"/><prim name="panel" material="panel107"/></obj>
    <obj name="panel108"><translate x="-5.500" y="4.500" z="2.99"/><prim name="panel" material="panel108"/></obj>
    <obj name="panel109"><translate x="-4.500" y="4.500" z="2.99"/><prim name="panel" material="panel109"/></obj>
    <obj name="panel110"><translate x="-3.500" y="4.500" z="2.99"/><prim name="panel" material="panel110"/></obj>
    <obj name="panel111"><translate x="-2.500" y="4.500" z="2.99"/><prim name="panel" material="panel111"/></obj>
    <obj name="panel112"><translate x="-1.500" y="4.500" z="2.99"/><prim name="panel" material="panel112"/></obj>
    <obj name="panel113"><translate x="-0.500" y="4.500" z="2.99"/><prim name="panel" material="panel113"/></obj>
    <obj name="panel114"><translate x="0.500" y="4.500" z="2.99"/><prim name="panel" material="panel114"/></obj>
    <obj name="panel115"><translate x="1.500" y="4.500" z="2.99"/><prim name="panel" material="panel115"/></obj>
    <obj name="panel116"><translate x="2.500" y="4.500" z="2.99"/><prim name="panel" material="panel116"/></obj>
    <obj name="panel117"><translate x="3.500" y="4.500" z="2.99"/><prim name="panel" material="panel117"/></obj>
    <obj name="panel118"><translate x="4.500" y="4.500" z="2.99"/><prim name="panel" material="panel118"/></obj>
    <obj name="panel119"><translate x="5.500" y="4.500" z="2.99"/><prim name="panel" material="panel119"/></obj>
  </objects>
</scene>
