<?xml version="1.0" encoding="UTF-8"?>
<!-- The simulated robot on this machine: rcnode, the simulator, the board's components (laser3d,
     camera, thermalcamera, differentialrobot) and the desktop's (fusion, mapper, novelty). RoboComp's rcmanager format, so its tools open it too.
       tools/rc up etc/deploy/simulated.xml        start what is not running, in dependency order
       tools/rc status etc/deploy/simulated.xml    alive or dead, uptime, pid
       tools/rc supervise etc/deploy/simulated.xml up, then restart what dies
       tools/rc down etc/deploy/simulated.xml      stop, in reverse order
     $RC_ROOT is this checkout and $RC_BUILD_DIR its build tree (docs/deploy.md); ports are those of
     etc/*.conf. Logs go to out/logs/ALIAS.log. -->
<rcmanager>

 <generalInformation>
  <editor path="kate" dock="false" />
  <timeouts fixed="1000.0" blink="300.0" />
  <clicks switch="2.0" interval="400.0" />
  <graph alpha="80.0" active="true" scale="200.0" />
  <graphTiming idletime="1000.0" focustime="500.0" fasttime="10.0" fastperiod="2000.0" />
  <simulation hookes="0.07" springlength="0.5" friction="0.4" step="0.5" fieldforce="20000.0" />
 </generalInformation>

 <!-- IceStorm in icebox: any Ice object answers ice_ping, so its TopicManager tells whether it is up. -->
 <node alias="rcnode" endpoint="IceStorm/TopicManager:tcp -h 127.0.0.1 -p 9999">
  <workingDir path="$RC_ROOT" />
  <upCommand command="tools/rcnode" />
  <downCommand command="" />
  <configFile path="etc/rcnode.conf" />
  <xpos value="-150.0" />
  <ypos value="0.0" />
  <radius value="10.0" />
  <color value="#3333FF" />
 </node>

 <node alias="simulator" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11100">
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/simulator etc/simulator.conf" />
  <downCommand command="" />
  <configFile path="etc/simulator.conf" />
  <xpos value="-150.0" />
  <ypos value="100.0" />
  <radius value="10.0" />
  <color value="#3333FF" />
 </node>

 <node alias="laser3d" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11003">
  <dependence alias="rcnode" />
  <dependence alias="simulator" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/laser3d etc/laser3d.conf" />
  <downCommand command="" />
  <configFile path="etc/laser3d.conf" />
  <xpos value="0.0" />
  <ypos value="50.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <node alias="camera" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11005">
  <dependence alias="rcnode" />
  <dependence alias="simulator" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/camera etc/camera.conf" />
  <downCommand command="" />
  <configFile path="etc/camera.conf" />
  <xpos value="0.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <node alias="thermalcamera" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11007">
  <dependence alias="rcnode" />
  <dependence alias="simulator" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/thermalcamera etc/thermalcamera.conf" />
  <downCommand command="" />
  <configFile path="etc/thermalcamera.conf" />
  <xpos value="0.0" />
  <ypos value="190.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <node alias="differentialrobot" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11008">
  <dependence alias="rcnode" />
  <dependence alias="simulator" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/differentialrobot etc/differentialrobot.conf" />
  <downCommand command="" />
  <configFile path="etc/differentialrobot.conf" />
  <xpos value="0.0" />
  <ypos value="260.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <!-- desktop side -->
 <node alias="fusion" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11010">
  <dependence alias="rcnode" />
  <dependence alias="laser3d" />
  <dependence alias="camera" />
  <dependence alias="thermalcamera" />
  <dependence alias="differentialrobot" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/fusion etc/fusion.conf" />
  <downCommand command="" />
  <configFile path="etc/fusion.conf" />
  <xpos value="150.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#33AA33" />
 </node>

 <node alias="mapper" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11020">
  <dependence alias="rcnode" />
  <dependence alias="fusion" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/mapper etc/mapper.conf" />
  <downCommand command="" />
  <configFile path="etc/mapper.conf" />
  <xpos value="300.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#33AA33" />
 </node>

 <node alias="novelty" endpoint="commonbehavior:tcp -h 127.0.0.1 -p 11030">
  <dependence alias="rcnode" />
  <dependence alias="mapper" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/novelty etc/novelty.conf" />
  <downCommand command="" />
  <configFile path="etc/novelty.conf" />
  <xpos value="450.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#33AA33" />
 </node>

</rcmanager>
