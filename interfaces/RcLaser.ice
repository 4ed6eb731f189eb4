// The project's own laser interfaces: stamped lines on an IceStorm topic and whole sweeps on request.
#ifndef RC_LASER_ICE
#define RC_LASER_ICE
#include <RcCommon.ice>
module rc
{
    // How to turn (range, beam angle, joint angle) into a point in the sensor-head frame:
    //   p_head = T_head_joint * Rot(jointAxis, jointAngle) * T_joint_laser * [r cos(b), r sin(b), 0]
    struct LaserKinematics
    {
        string kind;          // "nodding" or "rotating"
        Pose headFromJoint;   // T_head_joint
        double axisX; double axisY; double axisZ; // joint axis in the joint frame (unit)
        Pose jointFromLaser;  // T_joint_laser (at joint angle 0)
    };

    struct LaserInfo
    {
        string model;          // e.g. "UTM-30LX"
        string driver;         // "sim", "scip"
        int beams;             // beams per line (1081)
        float angleMinRad;     // azimuth of beam 0 in the laser frame
        float angleStepRad;    // azimuth increment per beam
        float beamTimeS;       // time between two beams (25 ms / 1440)
        float linePeriodS;     // time between two lines (25 ms)
        float rangeMinM;
        float rangeMaxM;
        LaserKinematics kinematics;
    };

    // One line of the laser: ranges in m (0 = no return), intensity, the joint angle at every beam.
    // Multi-echo (Laser3D.MultiEcho, or the simulator's Laser.MultiEcho; all three empty
    // otherwise): echoCounts per beam (0..3), and 3 slots per beam (beam i, echo e at 3i + e) of
    // the echoes' ranges (m) and intensities, nearest first, 0 past the count. rangesM keeps the
    // laser's primary return (what RoboCompLaser3D reports).
    struct LaserLine
    {
        long stampUs;          // acquisition time of beam 0
        long seq;              // line counter since start
        int sweepId;           // -1 while not inside a sweep
        float beamTimeS;
        float angleMinRad;
        float angleStepRad;
        FloatSeq rangesM;
        FloatSeq intensities;
        FloatSeq jointRad;
        ByteSeq echoCounts;
        FloatSeq echoRangesM;
        FloatSeq echoIntensities;
    };

    // A complete sweep: lines x beams, row-major (line-major), same conventions as LaserLine (the
    // echo columns per grid element: element k's echo e at 3k + e; empty unless every line has them).
    struct Sweep
    {
        int sweepId;
        int lines;
        int beams;
        float beamTimeS;
        float angleMinRad;
        float angleStepRad;
        LongSeq lineStampsUs;
        LongSeq lineSeqs;
        FloatSeq rangesM;
        FloatSeq intensities;
        FloatSeq jointRad;
        ByteSeq echoCounts;
        FloatSeq echoRangesM;
        FloatSeq echoIntensities;
    };

    // Published by laser3d on the topic "LaserLines".
    interface LaserLineTopic
    {
        void pushLine(LaserLine line);
    }
    // Published by laser3d on the topic "LaserSweeps" when a sweep completes (the header only).
    interface LaserSweepTopic
    {
        void sweepReady(int sweepId, int lines, long startUs, long endUs);
    }

    // Scan state, as laser3d reports it.
    struct Laser3DStatus
    {
        bool sweeping;
        bool continuous;
        int sweepsDone;
        int sweepsRequested;   // -1 when continuous
        float minAngRad;
        float maxAngRad;
        float speedRadS;
        float jointRad;
        long linesReceived;
        bool hardwareOk;
        string lastError;
    };

    // The SI twin of RoboCompLaser3D with typed errors, stamps and intensities.
    interface Laser3DExt
    {
        LaserInfo getInfo();
        // Same semantics as RoboCompLaser3D.moveToAndSweepAtSpeed; returns the period in s.
        int sweep(float minAngRad, float maxAngRad, float speedRadS, bool once, int numScans, out float periodS)
            throws InvalidArgument, HardwareFailed;
        void stop() throws HardwareFailed;
        Laser3DStatus getStatus();
        // The last complete sweep.
        ["marshaled-result"] idempotent Sweep getLastSweep() throws NotAvailable;
        // A recent sweep by id (kept in a short history).
        ["marshaled-result"] idempotent Sweep getSweep(int sweepId) throws NotAvailable;
    }
}
#endif
