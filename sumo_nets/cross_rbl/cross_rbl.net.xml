<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-12T08:27:53.518021+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="nodes.nod.xml"/>
        <edge-files value="edges.edg.xml"/>
        <connection-files value="connections.con.xml"/>
    </input>

    <output>
        <output-file value="cross_rbl.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-200.00,-200.00,200.00,200.00" origBoundary="-200.00,-200.00,200.00,200.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="6.51" length="9.03" shape="-1.60,7.20 -1.95,4.75 -3.00,3.00 -4.75,1.95 -7.20,1.60"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="14.40" shape="-1.60,7.20 -1.60,-7.20"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="8.00" length="14.19" shape="-1.60,7.20 -1.05,3.35 0.60,0.60 3.35,-1.05 7.20,-1.60"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="6.51" length="9.03" shape="7.20,1.60 4.75,1.95 3.00,3.00 1.95,4.75 1.60,7.20"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="13.89" length="14.40" shape="7.20,1.60 -7.20,1.60"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="8.00" length="14.19" shape="7.20,1.60 3.35,1.05 0.60,-0.60 -1.05,-3.35 -1.60,-7.20"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="6.51" length="9.03" shape="1.60,-7.20 1.95,-4.75 3.00,-3.00 4.75,-1.95 7.20,-1.60"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="13.89" length="14.40" shape="1.60,-7.20 1.60,7.20"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="8.00" length="14.19" shape="1.60,-7.20 1.05,-3.35 -0.60,-0.60 -3.35,1.05 -7.20,1.60"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="6.51" length="9.03" shape="-7.20,-1.60 -4.75,-1.95 -3.00,-3.00 -1.95,-4.75 -1.60,-7.20"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" speed="13.89" length="14.40" shape="-7.20,-1.60 7.20,-1.60"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="8.00" length="14.19" shape="-7.20,-1.60 -3.35,-1.05 -0.60,0.60 1.05,3.35 1.60,7.20"/>
    </edge>

    <edge id="E_in" from="E" to="C" priority="1">
        <lane id="E_in_0" index="0" speed="13.89" length="192.80" shape="200.00,1.60 7.20,1.60"/>
    </edge>
    <edge id="E_out" from="C" to="E" priority="1">
        <lane id="E_out_0" index="0" speed="13.89" length="192.80" shape="7.20,-1.60 200.00,-1.60"/>
    </edge>
    <edge id="N_in" from="N" to="C" priority="1">
        <lane id="N_in_0" index="0" speed="13.89" length="192.80" shape="-1.60,200.00 -1.60,7.20"/>
    </edge>
    <edge id="N_out" from="C" to="N" priority="1">
        <lane id="N_out_0" index="0" speed="13.89" length="192.80" shape="1.60,7.20 1.60,200.00"/>
    </edge>
    <edge id="S_in" from="S" to="C" priority="1">
        <lane id="S_in_0" index="0" speed="13.89" length="192.80" shape="1.60,-200.00 1.60,-7.20"/>
    </edge>
    <edge id="S_out" from="C" to="S" priority="1">
        <lane id="S_out_0" index="0" speed="13.89" length="192.80" shape="-1.60,-7.20 -1.60,-200.00"/>
    </edge>
    <edge id="W_in" from="W" to="C" priority="1">
        <lane id="W_in_0" index="0" speed="13.89" length="192.80" shape="-200.00,-1.60 -7.20,-1.60"/>
    </edge>
    <edge id="W_out" from="C" to="W" priority="1">
        <lane id="W_out_0" index="0" speed="13.89" length="192.80" shape="-7.20,1.60 -200.00,1.60"/>
    </edge>

    <junction id="C" type="right_before_left" x="0.00" y="0.00" incLanes="N_in_0 E_in_0 S_in_0 W_in_0" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_5_0 :C_6_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0" shape="-3.20,7.20 3.20,7.20 3.64,4.98 4.20,4.20 4.98,3.64 5.98,3.31 7.20,3.20 7.20,-3.20 4.98,-3.64 4.20,-4.20 3.64,-4.98 3.31,-5.98 3.20,-7.20 -3.20,-7.20 -3.64,-4.98 -4.20,-4.20 -4.98,-3.64 -5.98,-3.31 -7.20,-3.20 -7.20,3.20 -4.98,3.64 -4.20,4.20 -3.64,4.98 -3.31,5.98">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="111000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="110111000000" foes="110111110000" cont="0"/>
        <request index="3"  response="000000000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000000000111" foes="100110000111" cont="0"/>
        <request index="5"  response="111000000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000111000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000110011" foes="110000110111" cont="0"/>
        <request index="9"  response="000000000000" foes="000000100010" cont="0"/>
        <request index="10" response="000111000000" foes="000111100110" cont="0"/>
        <request index="11" response="000110011000" foes="000110111110" cont="0"/>
    </junction>
    <junction id="E" type="dead_end" x="200.00" y="0.00" incLanes="E_out_0" intLanes="" shape="200.00,0.00 200.00,-3.20 200.00,0.00"/>
    <junction id="N" type="dead_end" x="0.00" y="200.00" incLanes="N_out_0" intLanes="" shape="0.00,200.00 3.20,200.00 0.00,200.00"/>
    <junction id="S" type="dead_end" x="0.00" y="-200.00" incLanes="S_out_0" intLanes="" shape="0.00,-200.00 -3.20,-200.00 0.00,-200.00"/>
    <junction id="W" type="dead_end" x="-200.00" y="0.00" incLanes="W_out_0" intLanes="" shape="-200.00,0.00 -200.00,3.20 -200.00,0.00"/>

    <connection from="E_in" to="N_out" fromLane="0" toLane="0" via=":C_3_0" dir="r" state="M"/>
    <connection from="E_in" to="W_out" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="="/>
    <connection from="E_in" to="S_out" fromLane="0" toLane="0" via=":C_5_0" dir="l" state="="/>
    <connection from="N_in" to="W_out" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="M"/>
    <connection from="N_in" to="S_out" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="="/>
    <connection from="N_in" to="E_out" fromLane="0" toLane="0" via=":C_2_0" dir="l" state="="/>
    <connection from="S_in" to="E_out" fromLane="0" toLane="0" via=":C_6_0" dir="r" state="M"/>
    <connection from="S_in" to="N_out" fromLane="0" toLane="0" via=":C_7_0" dir="s" state="="/>
    <connection from="S_in" to="W_out" fromLane="0" toLane="0" via=":C_8_0" dir="l" state="="/>
    <connection from="W_in" to="S_out" fromLane="0" toLane="0" via=":C_9_0" dir="r" state="M"/>
    <connection from="W_in" to="E_out" fromLane="0" toLane="0" via=":C_10_0" dir="s" state="="/>
    <connection from="W_in" to="N_out" fromLane="0" toLane="0" via=":C_11_0" dir="l" state="="/>

    <connection from=":C_0" to="W_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="S_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="E_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_3" to="N_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_4" to="W_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="S_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_6" to="E_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_7" to="N_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_8" to="W_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_9" to="S_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_10" to="E_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_11" to="N_out" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
