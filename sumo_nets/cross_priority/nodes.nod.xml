<?xml version="1.0" encoding="UTF-8"?>
<!-- 4-way crossing, one lane each way; east-west is the major road (priority junction). -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="C" x="0.00" y="0.00" type="priority"/>
    <node id="N" x="0.00" y="200.00" type="dead_end"/>
    <node id="E" x="200.00" y="0.00" type="dead_end"/>
    <node id="S" x="0.00" y="-200.00" type="dead_end"/>
    <node id="W" x="-200.00" y="0.00" type="dead_end"/>
</nodes>
