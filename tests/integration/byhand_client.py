"""A RoboComp-style client for the by-hand session of the README: it loads RoboComp's Slice files
(interfaces/, wire-compatible with RoboComp's own), connects to the shipped configs' endpoints and
drives the base, takes a sweep, reads a camera image and a thermal frame. It prints one JSON line
with what it got; exit 1 with the reason when something does not answer.

    /usr/bin/python3 tests/integration/byhand_client.py [--drive-s 2] [--speed 200]
"""
import argparse
import json
import os
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SLICE = os.path.join(ROOT, "interfaces")

import Ice  # noqa: E402  (Debian's python3-zeroc-ice: run with /usr/bin/python3)

for f in ("DifferentialRobot.ice", "Laser3D.ice", "CameraSimple.ice", "RcCamera.ice"):
    Ice.loadSlice("-I/usr/share/ice/slice -I%s --all %s" % (SLICE, os.path.join(SLICE, f)))
import RoboCompCameraSimple  # noqa: E402
import RoboCompDifferentialRobot  # noqa: E402
import RoboCompLaser3D  # noqa: E402
import rc  # noqa: E402

# The endpoints of etc/differentialrobot.conf, laser3d.conf, camera.conf and thermalcamera.conf.
BASE = "differentialrobot:tcp -h 127.0.0.1 -p 10008"
LASER = "laser3d:tcp -h 127.0.0.1 -p 10003"
CAMERA = "camerasimple:tcp -h 127.0.0.1 -p 10005"
THERMAL = "thermalcamera:tcp -h 127.0.0.1 -p 10007"


def until_answers(what, call, timeout_s):
    """Components started by hand attach in any order: retry while they say what they wait for."""
    t0, said = time.time(), None
    while True:
        try:
            return call()
        except (Ice.UserException, Ice.UnknownUserException, Ice.ConnectionRefusedException) as e:
            why = getattr(e, "what", None) or getattr(e, "reason", None) or getattr(e, "unknown", None) or str(e)
            if why != said:
                print("%s: %s" % (what, why), file=sys.stderr)
                said = why
            if time.time() - t0 > timeout_s:
                raise SystemExit("%s did not answer within %.0f s: %s" % (what, timeout_s, why))
            time.sleep(0.2)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--drive-s", type=float, default=2.0, help="drive straight ahead this long (s)")
    ap.add_argument("--speed", type=float, default=200.0, help="advance speed (mm/s)")
    ap.add_argument("--wait-s", type=float, default=30.0, help="how long to wait for each component (s)")
    args = ap.parse_args()
    init = Ice.InitializationData()
    init.properties = Ice.createProperties()
    init.properties.setProperty("Ice.MessageSizeMax", "65536")
    with Ice.initialize(init) as ic:
        out = {}
        base = RoboCompDifferentialRobot.DifferentialRobotPrx.uncheckedCast(ic.stringToProxy(BASE))
        st = until_answers("differentialrobot", base.getBaseState, args.wait_s)
        base.resetOdometer()
        base.setSpeedBase(args.speed, 0.0)
        time.sleep(args.drive_s)
        base.stopBase()
        st = until_answers("differentialrobot (stopping)", lambda: _stopped(base), args.wait_s)
        out["base"] = {"x": st.x, "z": st.z, "alpha": st.alpha, "isMoving": st.isMoving}

        laser = RoboCompLaser3D.Laser3DPrx.uncheckedCast(ic.stringToProxy(LASER))
        conf = until_answers("laser3d", laser.getLaserConfData, args.wait_s)
        n_scans, period = until_answers("laser3d", lambda: laser.moveToAndSweepAtSpeed(-0.5, 0.5, 1.0, True, 1),
                                        args.wait_s)
        first = laser.getLaserData().seqNumber if laser.getLaserData().vector else -1
        data = until_answers("laser3d sweep", lambda: _new_sweep(laser, first), 4 * period + args.wait_s)
        ranges = [m.range for m in data.vector]
        tilts = [m.tiltAngle for m in data.vector]
        out["laser"] = {"nScans": n_scans, "period": period, "maxMeasures": conf.maxMeasures,
                        "measures": len(ranges), "seq": data.seqNumber,
                        "tilt_min": min(tilts), "tilt_max": max(tilts),
                        "returns": sum(1 for x in ranges if x > 0),
                        "median_range_mm": sorted(ranges)[len(ranges) // 2]}

        cam = RoboCompCameraSimple.CameraSimplePrx.uncheckedCast(ic.stringToProxy(CAMERA))
        img = until_answers("camera", cam.getImage, args.wait_s)
        px = img.image
        out["camera"] = {"width": img.width, "height": img.height, "depth": img.depth, "bytes": len(px),
                         "distinct_bytes": len(set(px[::97]))}

        th = rc.ThermalCameraPrx.uncheckedCast(ic.stringToProxy(THERMAL))
        f = until_answers("thermalcamera", th.getLastFrame, args.wait_s)
        t = sorted(f.temperatureC)
        out["thermal"] = {"width": f.intrinsics.width, "height": f.intrinsics.height, "pixels": len(t),
                          "min_c": t[0], "median_c": t[len(t) // 2], "max_c": t[-1], "pan": f.panRad}
        print(json.dumps(out))


def _stopped(base):
    st = base.getBaseState()
    if st.isMoving:
        raise Ice.UnknownUserException("the base is still braking")
    return st


def _new_sweep(laser, first):
    d = laser.getLaserData()
    if not d.vector or d.seqNumber == first:
        raise Ice.UnknownUserException("no new sweep yet")
    return d


if __name__ == "__main__":
    main()
