<?xml version='1.0' encoding='UTF-8'?>
<routes>
  <vType id="lead" length="5" minGap="2" accel="2" decel="8" emergencyDecel="9" sigma="0" speedDev="0" carFollowModel="Krauss" />
  <vType id="idm" length="5" minGap="2" accel="1.5" decel="2" emergencyDecel="9" tau="1" delta="4" speedDev="0" carFollowModel="IDM" />
  <route id="r" edges="road" />
  <vehicle id="veh0" type="lead" route="r" depart="0" departPos="300.000000" departSpeed="20" departLane="0" insertionChecks="none">
    <stop lane="road_0" startPos="339" endPos="340" duration="24" />
  </vehicle>
  <vehicle id="veh1" type="idm" route="r" depart="0" departPos="275.000000" departSpeed="20" departLane="0" insertionChecks="none" />
  <vehicle id="veh2" type="idm" route="r" depart="0" departPos="250.000000" departSpeed="20" departLane="0" insertionChecks="none" />
  <vehicle id="veh3" type="idm" route="r" depart="0" departPos="225.000000" departSpeed="20" departLane="0" insertionChecks="none" />
</routes>