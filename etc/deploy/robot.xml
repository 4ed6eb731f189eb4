<?xml version="1.0" encoding="UTF-8"?>
<!-- The real robot: the sensor components on the embedded board (host "board"), the rest on the
     desktop (host "desktop"). Both names must resolve on both machines (/etc/hosts or mDNS), and
     each machine has a checkout at $RC_ROOT with its build at $RC_BUILD_DIR.
     IceGrid deploys it across the two hosts later. By hand, run `tools/rc up etc/deploy/robot.xml`
     on each machine, telling it which host it is with the host option (docs/deploy.md): rc-deploy
     starts only the components of that host, and waits for the others to answer. The components' etc/*.conf bind 127.0.0.1; the commands below override the
     endpoints to listen on every interface and to find rcnode on the desktop. -->
<rcmanager>

 <generalInformation>
  <editor path="kate" dock="false" />
  <timeouts fixed="1000.0" blink="300.0" />
  <clicks switch="2.0" interval="400.0" />
  <graph alpha="80.0" active="true" scale="200.0" />
  <graphTiming idletime="1000.0" focustime="500.0" fasttime="10.0" fastperiod="2000.0" />
  <simulation hookes="0.07" springlength="0.5" friction="0.4" step="0.5" fieldforce="20000.0" />
 </generalInformation>

 <!-- desktop -->
 <node alias="rcnode" endpoint="IceStorm/TopicManager:tcp -h desktop -p 9999">
  <workingDir path="$RC_ROOT" />
  <upCommand command="tools/rcnode '--IceStorm.TopicManager.Endpoints=tcp -p 9999' '--IceStorm.Publish.Endpoints=tcp -p 9998'" />
  <downCommand command="" />
  <configFile path="etc/rcnode.conf" />
  <host value="desktop" />
  <xpos value="-150.0" />
  <ypos value="0.0" />
  <radius value="10.0" />
  <color value="#3333FF" />
 </node>

 <!-- board: the Hokuyo over USB (SCIP 2.0) on the step motor -->
 <node alias="laser3d" endpoint="commonbehavior:tcp -h board -p 11003">
  <dependence alias="rcnode" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/laser3d etc/laser3d.conf --Laser3D.Driver=scip --Laser3D.Device=/dev/ttyACM0 --Laser3D.Actuator=stepper '--Laser3D.Endpoints=tcp -p 10003' '--Laser3DExt.Endpoints=tcp -p 10004' '--CommonBehavior.Endpoints=tcp -p 11003' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/laser3d.conf" />
  <host value="board" />
  <xpos value="0.0" />
  <ypos value="-50.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <!-- board: the webcam (V4L2) -->
 <node alias="camera" endpoint="commonbehavior:tcp -h board -p 11005">
  <dependence alias="rcnode" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/camera etc/camera.conf --Camera.Driver=v4l2 --Camera.Device=/dev/video0 --Camera.Intrinsics=etc/calibration/rgb.yml '--CameraSimple.Endpoints=tcp -p 10005' '--CameraExt.Endpoints=tcp -p 10006' '--CommonBehavior.Endpoints=tcp -p 11005' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/camera.conf" />
  <host value="board" />
  <xpos value="0.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <!-- board: the radiometric thermal camera (V4L2 Y16) on its pan servo -->
 <node alias="thermalcamera" endpoint="commonbehavior:tcp -h board -p 11007">
  <dependence alias="rcnode" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/thermalcamera etc/thermalcamera.conf --Thermal.Driver=y16 --Thermal.Device=/dev/video1 '--ThermalCamera.Endpoints=tcp -p 10007' '--CommonBehavior.Endpoints=tcp -p 11007' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/thermalcamera.conf" />
  <host value="board" />
  <xpos value="0.0" />
  <ypos value="190.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <!-- board: the base, through the robot's RoboComp DifferentialRobot driver -->
 <node alias="differentialrobot" endpoint="commonbehavior:tcp -h board -p 11008">
  <dependence alias="rcnode" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/differentialrobot etc/differentialrobot.conf --Base.Driver=robocomp '--DifferentialRobot.Endpoints=tcp -p 10008' '--GenericBase.Endpoints=tcp -p 10009' '--CommonBehavior.Endpoints=tcp -p 11008' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/differentialrobot.conf" />
  <host value="board" />
  <xpos value="0.0" />
  <ypos value="260.0" />
  <radius value="10.0" />
  <color value="#FF3333" />
 </node>

 <!-- desktop: fusion, mapping, novelty -->
 <node alias="fusion" endpoint="commonbehavior:tcp -h desktop -p 11010">
  <dependence alias="rcnode" />
  <dependence alias="laser3d" />
  <dependence alias="camera" />
  <dependence alias="thermalcamera" />
  <dependence alias="differentialrobot" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/fusion etc/fusion.conf '--Fusion.Endpoints=tcp -p 10010' '--Subscriptions.Endpoints=tcp' '--CommonBehavior.Endpoints=tcp -p 11010' '--Laser3DExtProxy=laser3dext:tcp -h board -p 10004' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/fusion.conf" />
  <host value="desktop" />
  <xpos value="150.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#33AA33" />
 </node>

 <node alias="mapper" endpoint="commonbehavior:tcp -h desktop -p 11020">
  <dependence alias="rcnode" />
  <dependence alias="fusion" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/mapper etc/mapper.conf '--Mapper.Endpoints=tcp -p 10020' '--Subscriptions.Endpoints=tcp' '--CommonBehavior.Endpoints=tcp -p 11020' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/mapper.conf" />
  <host value="desktop" />
  <xpos value="300.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#33AA33" />
 </node>

 <node alias="novelty" endpoint="commonbehavior:tcp -h desktop -p 11030">
  <dependence alias="rcnode" />
  <dependence alias="mapper" />
  <workingDir path="$RC_ROOT" />
  <upCommand command="$RC_BUILD_DIR/bin/novelty etc/novelty.conf '--Novelty.Endpoints=tcp -p 10030' '--CommonBehavior.Endpoints=tcp -p 11030' '--MapperProxy=mapper:tcp -h desktop -p 10020' '--TopicManager.Proxy=IceStorm/TopicManager:tcp -h desktop -p 9999'" />
  <downCommand command="" />
  <configFile path="etc/novelty.conf" />
  <host value="desktop" />
  <xpos value="450.0" />
  <ypos value="120.0" />
  <radius value="10.0" />
  <color value="#33AA33" />
 </node>

</rcmanager>
