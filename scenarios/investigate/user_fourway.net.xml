<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-19T21:26:10.688452+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="n.edg.xml"/>
    </input>

    <output>
        <output-file value="user.net.xml"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="200.00,150.00" convBoundary="0.00,0.00,400.00,300.00" origBoundary="-200.00,-150.00,200.00,150.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="6.51" length="9.03" shape="198.40,160.40 198.05,157.95 197.00,156.20 195.25,155.15 192.80,154.80"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="11.11" length="20.80" shape="198.40,160.40 198.40,139.60"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="8.67" length="16.85" shape="198.40,160.40 198.95,155.15 200.60,151.40 203.35,149.15 207.20,148.40"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="6.51" length="9.03" shape="207.20,154.80 204.75,155.15 203.00,156.20 201.95,157.95 201.60,160.40"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="13.89" length="14.40" shape="207.20,154.80 192.80,154.80"/>
        <lane id=":C_4_1" index="1" speed="13.89" length="14.40" shape="207.20,151.60 192.80,151.60"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="8.67" length="3.71" shape="207.20,151.60 203.56,150.89"/>
    </edge>
    <edge id=":C_14" function="internal">
        <lane id=":C_14_0" index="0" speed="8.67" length="13.14" shape="203.56,150.89 203.35,150.85 200.60,148.60 198.95,144.85 198.40,139.60"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="6.51" length="9.03" shape="201.60,139.60 201.95,142.05 203.00,143.80 204.75,144.85 207.20,145.20"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="11.11" length="20.80" shape="201.60,139.60 201.60,160.40"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="8.67" length="16.85" shape="201.60,139.60 201.05,144.85 199.40,148.60 196.65,150.85 192.80,151.60"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" speed="6.51" length="9.03" shape="192.80,145.20 195.25,144.85 197.00,143.80 198.05,142.05 198.40,139.60"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="13.89" length="14.40" shape="192.80,145.20 207.20,145.20"/>
        <lane id=":C_11_1" index="1" speed="13.89" length="14.40" shape="192.80,148.40 207.20,148.40"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="8.67" length="3.71" shape="192.80,148.40 196.44,149.11"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" speed="8.67" length="13.14" shape="196.44,149.11 196.65,149.15 199.40,151.40 201.05,155.15 201.60,160.40"/>
    </edge>

    <edge id="C2E" from="C" to="E" priority="-1">
        <lane id="C2E_0" index="0" speed="13.89" length="192.80" shape="207.20,145.20 400.00,145.20"/>
        <lane id="C2E_1" index="1" speed="13.89" length="192.80" shape="207.20,148.40 400.00,148.40"/>
    </edge>
    <edge id="C2N" from="C" to="N" priority="-1">
        <lane id="C2N_0" index="0" speed="11.11" length="139.60" shape="201.60,160.40 201.60,300.00"/>
    </edge>
    <edge id="C2S" from="C" to="S" priority="-1">
        <lane id="C2S_0" index="0" speed="11.11" length="139.60" shape="198.40,139.60 198.40,0.00"/>
    </edge>
    <edge id="C2W" from="C" to="W" priority="-1">
        <lane id="C2W_0" index="0" speed="13.89" length="192.80" shape="192.80,154.80 0.00,154.80"/>
        <lane id="C2W_1" index="1" speed="13.89" length="192.80" shape="192.80,151.60 0.00,151.60"/>
    </edge>
    <edge id="E2C" from="E" to="C" priority="-1">
        <lane id="E2C_0" index="0" speed="13.89" length="192.80" shape="400.00,154.80 207.20,154.80"/>
        <lane id="E2C_1" index="1" speed="13.89" length="192.80" shape="400.00,151.60 207.20,151.60"/>
    </edge>
    <edge id="N2C" from="N" to="C" priority="-1">
        <lane id="N2C_0" index="0" speed="11.11" length="139.60" shape="198.40,300.00 198.40,160.40"/>
    </edge>
    <edge id="S2C" from="S" to="C" priority="-1">
        <lane id="S2C_0" index="0" speed="11.11" length="139.60" shape="201.60,0.00 201.60,139.60"/>
    </edge>
    <edge id="W2C" from="W" to="C" priority="-1">
        <lane id="W2C_0" index="0" speed="13.89" length="192.80" shape="0.00,145.20 192.80,145.20"/>
        <lane id="W2C_1" index="1" speed="13.89" length="192.80" shape="0.00,148.40 192.80,148.40"/>
    </edge>

    <junction id="C" type="priority" x="200.00" y="150.00" incLanes="N2C_0 E2C_0 E2C_1 S2C_0 W2C_0 W2C_1" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_4_1 :C_14_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0 :C_11_1 :C_15_0" shape="196.80,160.40 203.20,160.40 203.64,158.18 204.20,157.40 204.98,156.84 205.98,156.51 207.20,156.40 207.20,143.60 204.98,143.16 204.20,142.60 203.64,141.82 203.31,140.82 203.20,139.60 196.80,139.60 196.36,141.82 195.80,142.60 195.02,143.16 194.02,143.49 192.80,143.60 192.80,156.40 195.02,156.84 195.80,157.40 196.36,158.18 196.69,159.18">
        <request index="0"  response="00000000110000" foes="00000000110000" cont="0"/>
        <request index="1"  response="11110001110000" foes="11111001110000" cont="0"/>
        <request index="2"  response="11100101110000" foes="11100101110000" cont="0"/>
        <request index="3"  response="00000000000000" foes="10000100000000" cont="0"/>
        <request index="4"  response="00000000000000" foes="10001100000111" cont="0"/>
        <request index="5"  response="00000000000000" foes="10001100000111" cont="0"/>
        <request index="6"  response="01110000000000" foes="01111100000110" cont="1"/>
        <request index="7"  response="01100000000000" foes="01100000000000" cont="0"/>
        <request index="8"  response="11100001111000" foes="11100001111100" cont="0"/>
        <request index="9"  response="11100001110010" foes="11100001110010" cont="0"/>
        <request index="10" response="00000000000000" foes="00000001000010" cont="0"/>
        <request index="11" response="00000000000000" foes="00001111000110" cont="0"/>
        <request index="12" response="00000000000000" foes="00001111000110" cont="0"/>
        <request index="13" response="00000000111000" foes="00001100111110" cont="1"/>
    </junction>
    <junction id="E" type="dead_end" x="400.00" y="150.00" incLanes="C2E_0 C2E_1" intLanes="" shape="400.00,150.00 400.00,143.60 400.00,150.00"/>
    <junction id="N" type="dead_end" x="200.00" y="300.00" incLanes="C2N_0" intLanes="" shape="200.00,300.00 203.20,300.00 200.00,300.00"/>
    <junction id="S" type="dead_end" x="200.00" y="0.00" incLanes="C2S_0" intLanes="" shape="200.00,0.00 196.80,0.00 200.00,0.00"/>
    <junction id="W" type="dead_end" x="0.00" y="150.00" incLanes="C2W_0 C2W_1" intLanes="" shape="0.00,150.00 0.00,156.40 0.00,150.00"/>

    <junction id=":C_14_0" type="internal" x="203.56" y="150.89" incLanes=":C_6_0 W2C_0 W2C_1" intLanes=":C_1_0 :C_2_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0 :C_11_1"/>
    <junction id=":C_15_0" type="internal" x="196.44" y="149.11" incLanes=":C_13_0 E2C_0 E2C_1" intLanes=":C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_4_1 :C_8_0 :C_9_0"/>

    <connection from="E2C" to="C2N" fromLane="0" toLane="0" via=":C_3_0" dir="r" state="M"/>
    <connection from="E2C" to="C2W" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="M"/>
    <connection from="E2C" to="C2W" fromLane="1" toLane="1" via=":C_4_1" dir="s" state="M"/>
    <connection from="E2C" to="C2S" fromLane="1" toLane="0" via=":C_6_0" dir="l" state="m"/>
    <connection from="N2C" to="C2W" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="m"/>
    <connection from="N2C" to="C2S" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="m"/>
    <connection from="N2C" to="C2E" fromLane="0" toLane="1" via=":C_2_0" dir="l" state="m"/>
    <connection from="S2C" to="C2E" fromLane="0" toLane="0" via=":C_7_0" dir="r" state="m"/>
    <connection from="S2C" to="C2N" fromLane="0" toLane="0" via=":C_8_0" dir="s" state="m"/>
    <connection from="S2C" to="C2W" fromLane="0" toLane="1" via=":C_9_0" dir="l" state="m"/>
    <connection from="W2C" to="C2S" fromLane="0" toLane="0" via=":C_10_0" dir="r" state="M"/>
    <connection from="W2C" to="C2E" fromLane="0" toLane="0" via=":C_11_0" dir="s" state="M"/>
    <connection from="W2C" to="C2E" fromLane="1" toLane="1" via=":C_11_1" dir="s" state="M"/>
    <connection from="W2C" to="C2N" fromLane="1" toLane="0" via=":C_13_0" dir="l" state="m"/>

    <connection from=":C_0" to="C2W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="C2E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_3" to="C2N" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_4" to="C2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_4" to="C2W" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_6" to="C2S" fromLane="0" toLane="0" via=":C_14_0" dir="l" state="m"/>
    <connection from=":C_14" to="C2S" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_7" to="C2E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_8" to="C2N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="C2W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_10" to="C2S" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_11" to="C2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_11" to="C2E" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_13" to="C2N" fromLane="0" toLane="0" via=":C_15_0" dir="l" state="m"/>
    <connection from=":C_15" to="C2N" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
