// The project's own camera interfaces: stamped frames with intrinsics, RGB and thermal.
#ifndef RC_CAMERA_ICE
#define RC_CAMERA_ICE
#include <RcCommon.ice>
module rc
{
    // Pinhole with OpenCV's radial-tangential distortion; pixels; camera frame x right, y down, z forward.
    struct CameraIntrinsics
    {
        int width;
        int height;
        double fx; double fy; double cx; double cy;
        double k1; double k2; double p1; double p2; double k3;
    };

    struct RgbFrame
    {
        long stampUs;          // exposure time
        long frameId;
        CameraIntrinsics intrinsics;
        ByteSeq bgr;           // width * height * 3, row-major
    };

    // Published by `camera` on the topic "RgbFrames".
    interface RgbFrameTopic
    {
        void pushFrame(RgbFrame frame);
    }

    interface CameraExt
    {
        CameraIntrinsics getIntrinsics();
        ["marshaled-result"] idempotent RgbFrame getLastFrame() throws NotAvailable, HardwareFailed;
    }

    struct ThermalFrame
    {
        long stampUs;
        long frameId;
        CameraIntrinsics intrinsics;
        float panRad;          // pan-table angle at exposure
        FloatSeq temperatureC; // width * height, row-major
    };
    sequence<ThermalFrame> ThermalFrameSeq;

    // Published by `thermalcamera` on the topic "ThermalFrames".
    interface ThermalFrameTopic
    {
        void pushFrame(ThermalFrame frame);
    }

    // A temperature panorama stitched from pan steps, with every frame and its pan angle kept.
    struct Panorama
    {
        int width;
        int height;
        float panMinRad;       // azimuth of column 0's left edge
        float radPerColumn;
        float elevationTopRad; // elevation of row 0's top edge
        float radPerRow;
        FloatSeq temperatureC;
        ThermalFrameSeq frames;
    };

    struct PanStatus
    {
        float panRad;
        float targetRad;
        bool moving;
        float minRad;
        float maxRad;
        float maxSpeedRadS;
    };

    interface ThermalCamera
    {
        CameraIntrinsics getIntrinsics();
        ["marshaled-result"] idempotent ThermalFrame getLastFrame() throws NotAvailable, HardwareFailed;
        // Turns the pan table to angle at speed (rad, rad/s; within the table's limits).
        void setPan(float angleRad, float speedRadS) throws InvalidArgument, HardwareFailed;
        PanStatus getPanStatus() throws HardwareFailed;
        // Swings the table between minRad and maxRad at speedRadS (rad, rad/s; within the table's
        // limits) until the next setPan, sweepPan or takePanorama; timed by the table, so the
        // pattern is the same whatever the client's timing.
        void sweepPan(float minRad, float maxRad, float speedRadS) throws InvalidArgument, HardwareFailed;
        // Steps the table from minRad to maxRad and stitches the frames (blocks until done).
        Panorama takePanorama(float minRad, float maxRad, int steps) throws InvalidArgument, HardwareFailed;
    }
}
#endif
