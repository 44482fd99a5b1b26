<?xml version="1.0" encoding="UTF-8"?>
<!-- Every movement from every arm: right, straight and left; no U-turns. With two lanes the right lane turns right or goes straight and the left lane goes straight or turns left. -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="N_in" to="E_out" fromLane="1" toLane="1"/>  <!-- left -->
    <connection from="N_in" to="S_out" fromLane="0" toLane="0"/>  <!-- straight -->
    <connection from="N_in" to="S_out" fromLane="1" toLane="1"/>  <!-- straight -->
    <connection from="N_in" to="W_out" fromLane="0" toLane="0"/>  <!-- right -->
    <connection from="E_in" to="N_out" fromLane="0" toLane="0"/>  <!-- right -->
    <connection from="E_in" to="S_out" fromLane="1" toLane="1"/>  <!-- left -->
    <connection from="E_in" to="W_out" fromLane="0" toLane="0"/>  <!-- straight -->
    <connection from="E_in" to="W_out" fromLane="1" toLane="1"/>  <!-- straight -->
    <connection from="S_in" to="N_out" fromLane="0" toLane="0"/>  <!-- straight -->
    <connection from="S_in" to="N_out" fromLane="1" toLane="1"/>  <!-- straight -->
    <connection from="S_in" to="E_out" fromLane="0" toLane="0"/>  <!-- right -->
    <connection from="S_in" to="W_out" fromLane="1" toLane="1"/>  <!-- left -->
    <connection from="W_in" to="N_out" fromLane="1" toLane="1"/>  <!-- left -->
    <connection from="W_in" to="E_out" fromLane="0" toLane="0"/>  <!-- straight -->
    <connection from="W_in" to="E_out" fromLane="1" toLane="1"/>  <!-- straight -->
    <connection from="W_in" to="S_out" fromLane="0" toLane="0"/>  <!-- right -->
</connections>
