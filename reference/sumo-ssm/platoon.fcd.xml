<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-22T01:47:17.193596+00:00 by Eclipse SUMO sumo 1.28.0
<sumoConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/sumoConfiguration.xsd">

    <input>
        <net-file value="road.net.xml"/>
        <route-files value="platoon.rou.xml"/>
    </input>

    <output>
        <precision value="6"/>
        <fcd-output value="platoon.fcd.xml"/>
        <fcd-output.attributes value="id,type,pos,speed,lane"/>
    </output>

    <time>
        <end value="12"/>
        <step-length value="0.5"/>
    </time>

    <processing>
        <collision.action value="warn"/>
    </processing>

    <report>
        <duration-log.disable value="true"/>
        <no-step-log value="true"/>
    </report>

    <ssm_device>
        <device.ssm.probability value="1"/>
        <device.ssm.measures value="TTC"/>
        <device.ssm.thresholds value="3"/>
        <device.ssm.trajectories value="true"/>
        <device.ssm.range value="1000"/>
        <device.ssm.file value="ssm.xml"/>
    </ssm_device>

    <random_number>
        <seed value="1"/>
    </random_number>

</sumoConfiguration>
-->

<fcd-export xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/fcd_file.xsd">
    <timestep time="0.000">
        <vehicle id="veh0" type="lead" speed="20.000000" pos="300.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="20.000000" pos="275.000000" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="20.000000" pos="250.000000" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="20.000000" pos="225.000000" lane="road_0"/>
    </timestep>
    <timestep time="0.500">
        <vehicle id="veh0" type="lead" speed="21.000000" pos="310.500000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="19.738021" pos="284.869010" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="19.738021" pos="259.869010" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="19.738021" pos="234.869010" lane="road_0"/>
    </timestep>
    <timestep time="1.000">
        <vehicle id="veh0" type="lead" speed="19.800000" pos="320.400000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="19.953077" pos="294.845549" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="19.500146" pos="269.619083" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="19.500146" pos="244.619083" lane="road_0"/>
    </timestep>
    <timestep time="1.500">
        <vehicle id="veh0" type="lead" speed="15.800000" pos="328.300000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="19.676119" pos="304.683608" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="19.462940" pos="279.350553" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="19.283901" pos="254.261034" lane="road_0"/>
    </timestep>
    <timestep time="2.000">
        <vehicle id="veh0" type="lead" speed="11.800000" pos="334.200000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="17.151743" pos="313.259480" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="19.351150" pos="289.026128" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="19.159258" pos="263.840663" lane="road_0"/>
    </timestep>
    <timestep time="2.500">
        <vehicle id="veh0" type="lead" speed="7.800000" pos="338.100000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="13.572686" pos="320.045823" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="18.023097" pos="298.037677" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="19.055745" pos="273.368535" lane="road_0"/>
    </timestep>
    <timestep time="3.000">
        <vehicle id="veh0" type="lead" speed="3.800000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="9.921253" pos="325.006450" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="15.124877" pos="305.600115" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="18.418201" pos="282.577636" lane="road_0"/>
    </timestep>
    <timestep time="3.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="6.326268" pos="328.169584" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="11.788667" pos="311.494449" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="16.409010" pos="290.782141" lane="road_0"/>
    </timestep>
    <timestep time="4.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="3.019879" pos="329.679523" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="8.492958" pos="315.740927" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="13.476630" pos="297.520456" lane="road_0"/>
    </timestep>
    <timestep time="4.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="2.243833" pos="330.801440" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="5.476756" pos="318.479305" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="10.431188" pos="302.736050" lane="road_0"/>
    </timestep>
    <timestep time="5.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="1.624098" pos="331.613489" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="4.253943" pos="320.606277" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="7.617118" pos="306.544609" lane="road_0"/>
    </timestep>
    <timestep time="5.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="1.125776" pos="332.176377" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="3.292177" pos="322.252365" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="6.113166" pos="309.601192" lane="road_0"/>
    </timestep>
    <timestep time="6.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.739380" pos="332.546067" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="2.487864" pos="323.496297" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="4.926372" pos="312.064378" lane="road_0"/>
    </timestep>
    <timestep time="6.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.455351" pos="332.773742" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="1.817242" pos="324.404918" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="3.917561" pos="314.023159" lane="road_0"/>
    </timestep>
    <timestep time="7.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.259248" pos="332.903366" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="1.273439" pos="325.041638" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="3.046469" pos="315.546393" lane="road_0"/>
    </timestep>
    <timestep time="7.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.133184" pos="332.969958" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.849413" pos="325.466344" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="2.302309" pos="316.697548" lane="road_0"/>
    </timestep>
    <timestep time="8.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.058687" pos="332.999302" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.533769" pos="325.733228" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="1.681414" pos="317.538254" lane="road_0"/>
    </timestep>
    <timestep time="8.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.019115" pos="333.008859" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.311007" pos="325.888732" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="1.179176" pos="318.127843" lane="road_0"/>
    </timestep>
    <timestep time="9.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.001090" pos="333.009404" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.163326" pos="325.970395" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="0.787610" pos="318.521648" lane="road_0"/>
    </timestep>
    <timestep time="9.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.000000" pos="333.009404" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.072679" pos="326.006734" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="0.495149" pos="318.769222" lane="road_0"/>
    </timestep>
    <timestep time="10.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.000000" pos="333.009404" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.024531" pos="326.018999" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="0.287443" pos="318.912943" lane="road_0"/>
    </timestep>
    <timestep time="10.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.000000" pos="333.009404" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.002383" pos="326.020191" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="0.149590" pos="318.987738" lane="road_0"/>
    </timestep>
    <timestep time="11.000">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.000000" pos="333.009404" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.000000" pos="326.020191" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="0.065042" pos="319.020259" lane="road_0"/>
    </timestep>
    <timestep time="11.500">
        <vehicle id="veh0" type="lead" speed="0.000000" pos="340.000000" lane="road_0"/>
        <vehicle id="veh1" type="idm" speed="0.000000" pos="333.009404" lane="road_0"/>
        <vehicle id="veh2" type="idm" speed="0.000000" pos="326.020191" lane="road_0"/>
        <vehicle id="veh3" type="idm" speed="0.020589" pos="319.030554" lane="road_0"/>
    </timestep>
</fcd-export>
