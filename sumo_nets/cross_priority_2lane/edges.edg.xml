<?xml version="1.0" encoding="UTF-8"?>
<!-- Approach (A_in) and exit (A_out) edges of each arm; the east-west road is the major one where priorities differ. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="N_in" from="N" to="C" priority="1" numLanes="2" speed="13.89"/>
    <edge id="N_out" from="C" to="N" priority="1" numLanes="2" speed="13.89"/>
    <edge id="E_in" from="E" to="C" priority="2" numLanes="2" speed="13.89"/>
    <edge id="E_out" from="C" to="E" priority="2" numLanes="2" speed="13.89"/>
    <edge id="S_in" from="S" to="C" priority="1" numLanes="2" speed="13.89"/>
    <edge id="S_out" from="C" to="S" priority="1" numLanes="2" speed="13.89"/>
    <edge id="W_in" from="W" to="C" priority="2" numLanes="2" speed="13.89"/>
    <edge id="W_out" from="C" to="W" priority="2" numLanes="2" speed="13.89"/>
</edges>
