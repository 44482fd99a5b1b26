<?xml version="1.0" encoding="UTF-8"?>
<!-- Vehicle types and one route per movement (route id FROM_TO). Vehicles themselves are added per episode by the env from its seeded RNG. -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <!-- SUMO's own driver, kept at or under the speed limit (speedFactor capped at 1.0). -->
    <vType id="honest" vClass="passenger" length="5.00" width="1.80" minGap="2.50" accel="2.60" decel="4.50" emergencyDecel="9.00" sigma="0.50" speedFactor="normc(0.95,0.05,0.80,1.00)" color="0.6,0.6,0.6"/>
    <!-- Adversaries that break rules (scripted active-evident, learned attackers): no dawdling; their speed factor
         and speed mode are set when they enter. Passive adversaries drive as "honest". -->
    <vType id="adversary" vClass="passenger" length="5.00" width="1.80" minGap="2.50" accel="3.00" decel="4.50" emergencyDecel="9.00" sigma="0.00" speedFactor="1.00" speedDev="0" color="0.9,0.1,0.1"/>
    <!-- RL-controlled: no dawdling (sigma 0) so the policy alone sets the speed. speedDev="0": SUMO otherwise draws
         each vehicle's speed factor around 1.00 with a deviation of 0.1 (its passenger default), and a crossed ego
         that drives on as SUMO's driver would go up to 20 % over the limit and fail the misbehaviour speed check. -->
    <vType id="ego" vClass="passenger" length="5.00" width="1.80" minGap="2.50" accel="3.00" decel="4.50" emergencyDecel="9.00" sigma="0.00" speedFactor="1.00" speedDev="0" color="0.1,0.4,1.0"/>
    <route id="N_E" edges="N_in E_out"/>  <!-- left -->
    <route id="N_S" edges="N_in S_out"/>  <!-- straight -->
    <route id="N_W" edges="N_in W_out"/>  <!-- right -->
    <route id="E_N" edges="E_in N_out"/>  <!-- right -->
    <route id="E_S" edges="E_in S_out"/>  <!-- left -->
    <route id="E_W" edges="E_in W_out"/>  <!-- straight -->
    <route id="S_N" edges="S_in N_out"/>  <!-- straight -->
    <route id="S_E" edges="S_in E_out"/>  <!-- right -->
    <route id="S_W" edges="S_in W_out"/>  <!-- left -->
    <route id="W_N" edges="W_in N_out"/>  <!-- left -->
    <route id="W_E" edges="W_in E_out"/>  <!-- straight -->
    <route id="W_S" edges="W_in S_out"/>  <!-- right -->
</routes>
