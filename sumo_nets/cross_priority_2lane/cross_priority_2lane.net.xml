<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-12T08:27:53.413533+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="nodes.nod.xml"/>
        <edge-files value="edges.edg.xml"/>
        <connection-files value="connections.con.xml"/>
    </input>

    <output>
        <output-file value="cross_priority_2lane.net.xml"/>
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
        <lane id=":C_0_0" index="0" speed="6.51" length="9.03" shape="-4.80,10.40 -5.15,7.95 -6.20,6.20 -7.95,5.15 -10.40,4.80"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="20.80" shape="-4.80,10.40 -4.80,-10.40"/>
        <lane id=":C_1_1" index="1" speed="13.89" length="20.80" shape="-1.60,10.40 -1.60,-10.40"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="9.26" length="19.35" shape="-1.60,10.40 -0.85,5.15 1.40,1.40 5.15,-0.85 10.40,-1.60"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="6.51" length="9.03" shape="10.40,4.80 7.95,5.15 6.20,6.20 5.15,7.95 4.80,10.40"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="13.89" length="20.80" shape="10.40,4.80 -10.40,4.80"/>
        <lane id=":C_5_1" index="1" speed="13.89" length="20.80" shape="10.40,1.60 -10.40,1.60"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="9.26" length="5.01" shape="10.40,1.60 5.44,0.89"/>
    </edge>
    <edge id=":C_16" function="internal">
        <lane id=":C_16_0" index="0" speed="9.26" length="14.34" shape="5.44,0.89 5.15,0.85 1.40,-1.40 -0.85,-5.15 -1.60,-10.40"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="6.51" length="9.03" shape="4.80,-10.40 5.15,-7.95 6.20,-6.20 7.95,-5.15 10.40,-4.80"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="13.89" length="20.80" shape="4.80,-10.40 4.80,10.40"/>
        <lane id=":C_9_1" index="1" speed="13.89" length="20.80" shape="1.60,-10.40 1.60,10.40"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="9.26" length="19.35" shape="1.60,-10.40 0.85,-5.15 -1.40,-1.40 -5.15,0.85 -10.40,1.60"/>
    </edge>
    <edge id=":C_12" function="internal">
        <lane id=":C_12_0" index="0" speed="6.51" length="9.03" shape="-10.40,-4.80 -7.95,-5.15 -6.20,-6.20 -5.15,-7.95 -4.80,-10.40"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="13.89" length="20.80" shape="-10.40,-4.80 10.40,-4.80"/>
        <lane id=":C_13_1" index="1" speed="13.89" length="20.80" shape="-10.40,-1.60 10.40,-1.60"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" speed="9.26" length="5.01" shape="-10.40,-1.60 -5.44,-0.89"/>
    </edge>
    <edge id=":C_17" function="internal">
        <lane id=":C_17_0" index="0" speed="9.26" length="14.34" shape="-5.44,-0.89 -5.15,-0.85 -1.40,1.40 0.85,5.15 1.60,10.40"/>
    </edge>

    <edge id="E_in" from="E" to="C" priority="2">
        <lane id="E_in_0" index="0" speed="13.89" length="189.60" shape="200.00,4.80 10.40,4.80"/>
        <lane id="E_in_1" index="1" speed="13.89" length="189.60" shape="200.00,1.60 10.40,1.60"/>
    </edge>
    <edge id="E_out" from="C" to="E" priority="2">
        <lane id="E_out_0" index="0" speed="13.89" length="189.60" shape="10.40,-4.80 200.00,-4.80"/>
        <lane id="E_out_1" index="1" speed="13.89" length="189.60" shape="10.40,-1.60 200.00,-1.60"/>
    </edge>
    <edge id="N_in" from="N" to="C" priority="1">
        <lane id="N_in_0" index="0" speed="13.89" length="189.60" shape="-4.80,200.00 -4.80,10.40"/>
        <lane id="N_in_1" index="1" speed="13.89" length="189.60" shape="-1.60,200.00 -1.60,10.40"/>
    </edge>
    <edge id="N_out" from="C" to="N" priority="1">
        <lane id="N_out_0" index="0" speed="13.89" length="189.60" shape="4.80,10.40 4.80,200.00"/>
        <lane id="N_out_1" index="1" speed="13.89" length="189.60" shape="1.60,10.40 1.60,200.00"/>
    </edge>
    <edge id="S_in" from="S" to="C" priority="1">
        <lane id="S_in_0" index="0" speed="13.89" length="189.60" shape="4.80,-200.00 4.80,-10.40"/>
        <lane id="S_in_1" index="1" speed="13.89" length="189.60" shape="1.60,-200.00 1.60,-10.40"/>
    </edge>
    <edge id="S_out" from="C" to="S" priority="1">
        <lane id="S_out_0" index="0" speed="13.89" length="189.60" shape="-4.80,-10.40 -4.80,-200.00"/>
        <lane id="S_out_1" index="1" speed="13.89" length="189.60" shape="-1.60,-10.40 -1.60,-200.00"/>
    </edge>
    <edge id="W_in" from="W" to="C" priority="2">
        <lane id="W_in_0" index="0" speed="13.89" length="189.60" shape="-200.00,-4.80 -10.40,-4.80"/>
        <lane id="W_in_1" index="1" speed="13.89" length="189.60" shape="-200.00,-1.60 -10.40,-1.60"/>
    </edge>
    <edge id="W_out" from="C" to="W" priority="2">
        <lane id="W_out_0" index="0" speed="13.89" length="189.60" shape="-10.40,4.80 -200.00,4.80"/>
        <lane id="W_out_1" index="1" speed="13.89" length="189.60" shape="-10.40,1.60 -200.00,1.60"/>
    </edge>

    <junction id="C" type="priority" x="0.00" y="0.00" incLanes="N_in_0 N_in_1 E_in_0 E_in_1 S_in_0 S_in_1 W_in_0 W_in_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_3_0 :C_4_0 :C_5_0 :C_5_1 :C_16_0 :C_8_0 :C_9_0 :C_9_1 :C_11_0 :C_12_0 :C_13_0 :C_13_1 :C_17_0" shape="-6.40,10.40 6.40,10.40 6.84,8.18 7.40,7.40 8.18,6.84 9.18,6.51 10.40,6.40 10.40,-6.40 8.18,-6.84 7.40,-7.40 6.84,-8.18 6.51,-9.18 6.40,-10.40 -6.40,-10.40 -6.84,-8.18 -7.40,-7.40 -8.18,-6.84 -9.18,-6.51 -10.40,-6.40 -10.40,6.40 -8.18,6.84 -7.40,7.40 -6.84,8.18 -6.51,9.18">
        <request index="0"  response="0000000001100000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1111000011100000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1111000011100000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1110011011100000" foes="1110011011100000" cont="0"/>
        <request index="4"  response="0000000000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000000000000000" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000000000000000" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110000000000000" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0110000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="1110000011110000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1110000011110000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1110000011100110" foes="1110000011100110" cont="0"/>
        <request index="12" response="0000000000000000" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000000000000000" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000000000000000" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000000001100000" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="E" type="dead_end" x="200.00" y="0.00" incLanes="E_out_0 E_out_1" intLanes="" shape="200.00,0.00 200.00,-6.40 200.00,0.00"/>
    <junction id="N" type="dead_end" x="0.00" y="200.00" incLanes="N_out_0 N_out_1" intLanes="" shape="0.00,200.00 6.40,200.00 0.00,200.00"/>
    <junction id="S" type="dead_end" x="0.00" y="-200.00" incLanes="S_out_0 S_out_1" intLanes="" shape="0.00,-200.00 -6.40,-200.00 0.00,-200.00"/>
    <junction id="W" type="dead_end" x="-200.00" y="0.00" incLanes="W_out_0 W_out_1" intLanes="" shape="-200.00,0.00 -200.00,6.40 -200.00,0.00"/>

    <junction id=":C_16_0" type="internal" x="5.44" y="0.89" incLanes=":C_7_0 W_in_0 W_in_1" intLanes=":C_1_0 :C_1_1 :C_3_0 :C_9_0 :C_9_1 :C_11_0 :C_12_0 :C_13_0 :C_13_1"/>
    <junction id=":C_17_0" type="internal" x="-5.44" y="-0.89" incLanes=":C_15_0 E_in_0 E_in_1" intLanes=":C_1_0 :C_1_1 :C_3_0 :C_4_0 :C_5_0 :C_5_1 :C_9_0 :C_9_1 :C_11_0"/>

    <connection from="E_in" to="N_out" fromLane="0" toLane="0" via=":C_4_0" dir="r" state="M"/>
    <connection from="E_in" to="W_out" fromLane="0" toLane="0" via=":C_5_0" dir="s" state="M"/>
    <connection from="E_in" to="W_out" fromLane="1" toLane="1" via=":C_5_1" dir="s" state="M"/>
    <connection from="E_in" to="S_out" fromLane="1" toLane="1" via=":C_7_0" dir="l" state="m"/>
    <connection from="N_in" to="W_out" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="m"/>
    <connection from="N_in" to="S_out" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="m"/>
    <connection from="N_in" to="S_out" fromLane="1" toLane="1" via=":C_1_1" dir="s" state="m"/>
    <connection from="N_in" to="E_out" fromLane="1" toLane="1" via=":C_3_0" dir="l" state="m"/>
    <connection from="S_in" to="E_out" fromLane="0" toLane="0" via=":C_8_0" dir="r" state="m"/>
    <connection from="S_in" to="N_out" fromLane="0" toLane="0" via=":C_9_0" dir="s" state="m"/>
    <connection from="S_in" to="N_out" fromLane="1" toLane="1" via=":C_9_1" dir="s" state="m"/>
    <connection from="S_in" to="W_out" fromLane="1" toLane="1" via=":C_11_0" dir="l" state="m"/>
    <connection from="W_in" to="S_out" fromLane="0" toLane="0" via=":C_12_0" dir="r" state="M"/>
    <connection from="W_in" to="E_out" fromLane="0" toLane="0" via=":C_13_0" dir="s" state="M"/>
    <connection from="W_in" to="E_out" fromLane="1" toLane="1" via=":C_13_1" dir="s" state="M"/>
    <connection from="W_in" to="N_out" fromLane="1" toLane="1" via=":C_15_0" dir="l" state="m"/>

    <connection from=":C_0" to="W_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="S_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_1" to="S_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_3" to="E_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_4" to="N_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_5" to="W_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="W_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_7" to="S_out" fromLane="0" toLane="1" via=":C_16_0" dir="l" state="m"/>
    <connection from=":C_16" to="S_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_8" to="E_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_9" to="N_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="N_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_11" to="W_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_12" to="S_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_13" to="E_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_13" to="E_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_15" to="N_out" fromLane="0" toLane="1" via=":C_17_0" dir="l" state="m"/>
    <connection from=":C_17" to="N_out" fromLane="0" toLane="1" dir="l" state="M"/>

</net>
