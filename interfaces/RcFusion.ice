// Fused sweeps: every laser point of one sweep with its colour and temperature, served and
// published by the `fusion` component (desktop side). SI units, microsecond stamps.
#ifndef RC_FUSION_ICE
#define RC_FUSION_ICE
#include <RcCommon.ice>
#include <RcMapper.ice>
module rc
{
    // Bits of FusedSweep.flags, one byte per point.
    const int FlagRgb = 1;            // rgb holds a colour seen by the RGB camera
    const int FlagTemperature = 2;    // temperatureC holds a valid temperature
    const int FlagOccluded = 4;       // in a camera's view but hidden behind nearer surfaces
    const int FlagGlancing = 8;       // thermal glancing angle above the limit (45 deg by default)
    const int FlagTooFar = 16;        // beyond the thermal distance limit
    const int FlagMixedEdge = 32;     // mixed return at a depth edge (conical beam): excluded
    const int FlagHot = 64;           // binarised map: above the hot threshold
    const int FlagThermalEdge = 128;  // the only thermal views straddled a temperature step: no temperature

    struct FusedSweep
    {
        int sweepId;
        long startUs;             // stamp of the first beam
        long endUs;               // stamp of the last beam
        Pose worldFromRobotStart; // odometry pose T_world_robot at startUs
        Pose worldFromRobotEnd;   // ... and at endUs
        int points;
        FloatSeq xyzWorld;        // 3 * points, odometry world frame, m
        FloatSeq xyzSensor;       // 3 * points, robot frame at the beam's own stamp, m
        ByteSeq rgb;              // 3 * points (r, g, b); 0 where FlagRgb is not set
        FloatSeq temperatureC;    // points; NaN where FlagTemperature is not set
        FloatSeq intensity;       // points
        FloatSeq glancingRad;     // points; angle between the thermal ray and the surface normal
        LongSeq stampsUs;         // points; beam stamps
        ByteSeq flags;            // points; Flag* bits
        IntSeq thermalFrameIds;   // points; frame that gave the temperature, -1 if none
        float hotThresholdC;      // threshold used for FlagHot
    };

    // A victim as fusion tracks it (docs/victims.md: victims.json has the same fields). From
    // getVictims in the odometry world frame; from getVictimsPlaced in the mapper's map frame.
    struct Victim
    {
        int id;                                // stays with the victim across sweeps (getVictims)
        double x; double y; double z;          // body centre, m
        double sizeX; double sizeY; double sizeZ; // axis-aligned body box, m
        float peakC;
        float meanC;
        int points;                            // hot points
        LongSeq seenStampsUs;                  // sweep start stamps that saw it
        double lengthM; double widthM; double heightM; // oriented body extent (main axis, across, top above floor), m
        string posture;                        // lying, side, curled, sitting or unknown
        float confidence;                      // [0, 1]: the geometric mean of the three parts
        float confidenceTemperature;           // mean/peak inside the human band
        float confidenceShape;                 // body estimate of human size and shape
        float confidenceEvidence;              // sweeps and hot points behind it
        int bodyPoints;                        // laser points of the body estimate
        IntSeq thermalFrameIds;                // thermal frames that gave its hot points
    };
    sequence<Victim> VictimSeq;

    dictionary<string, long> DropCounts;

    struct FusionStatus
    {
        long linesReceived;
        long rgbFramesReceived;
        long thermalFramesReceived;
        long odometryReceived;
        int sweepsFused;
        int lastSweepId;
        float lastSweepSeconds;    // CPU time of the last fusion
        float hotThresholdC;
        string lastError;
        // What fusion dropped or went on without, by cause (docs/components.md#fusion): lines,
        // frames and odometry missed (a gap in the sender's counter), late, out of order;
        // sweeps dropped, timed out, failed; malformed inputs.
        DropCounts drops;
    };

    interface FusedSweepTopic
    {
        void pushSweep(FusedSweep sweep);
    }

    interface Fusion
    {
        FusionStatus getStatus();
        ["marshaled-result"] idempotent FusedSweep getLastSweep() throws NotAvailable;
        ["marshaled-result"] idempotent FusedSweep getSweep(int sweepId) throws NotAvailable;
        idempotent VictimSeq getVictims();     // the live tracker's, odometry frame
        // The victims in the map frame (docs/victims.md, "Placement in the map"): the same tracker
        // run again over every kept sweep's victim evidence (Fusion.Victims.KeptSweeps), each sweep
        // first moved by its own mapper correction, worldFromRobot * worldFromRobotOdometry^-1 of
        // the pose with its start stamp (Mapper.getSweepPoses(); a sweep without one takes the pose
        // nearest in time). Ids are this run's own. InvalidArgument: a pose is not rigid;
        // NotAvailable: poses is empty while sweeps were fused, or no evidence is kept.
        idempotent VictimSeq getVictimsPlaced(SweepPoseSeq poses) throws InvalidArgument, NotAvailable;
        // Writes the last sweep (or the accumulated map when sweepId < 0) as binary PLY or PCD
        // by extension, inside the component's output folder only.
        void save(int sweepId, string fileName) throws InvalidArgument, NotAvailable;
        void setHotThreshold(float celsius) throws InvalidArgument;   // NaN: automatic
    }
}
#endif
