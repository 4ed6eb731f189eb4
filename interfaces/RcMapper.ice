// The `mapper` component: registers fused sweeps into a global map (ICP, point-to-plane,
// Thermo-ICP, odometry, loop closure) and serves the map, the poses and the last registration.
#ifndef RC_MAPPER_ICE
#define RC_MAPPER_ICE
#include <RcCommon.ice>
module rc
{
    struct RegistrationReport
    {
        int sourceSweepId;
        int targetSweepId;        // -1: against the map
        string method;            // "p2p", "p2plane", "thermo"
        Pose targetFromSource;
        bool converged;
        int iterations;
        double fitness;           // fraction of source points with an inlier pair
        double inlierRmseM;
        DoubleSeq hessian;        // 6x6 row-major over (rx ry rz tx ty tz)
        bool degenerate;
        DoubleSeq degenerateDirections; // 6 numbers per unconstrained direction
        double seconds;
    };

    struct KeyframePose
    {
        int sweepId;
        long stampUs;
        Pose worldFromRobotOdometry;  // as the odometry said
        Pose worldFromRobot;          // after registration and pose-graph optimisation
    };
    sequence<KeyframePose> KeyframePoseSeq;

    // The pose of one mapped sweep (getSweepPoses): a keyframe's, or a tracked sweep's, which is
    // held relative to its reference keyframe and moves with it when the pose graph is optimised.
    struct SweepPose
    {
        int sweepId;
        long stampUs;                 // the sweep's start stamp (FusedSweep.startUs)
        bool keyframe;
        Pose worldFromRobotOdometry;  // as the odometry said (FusedSweep.worldFromRobotStart)
        Pose worldFromRobot;          // after registration and pose-graph optimisation
    };
    sequence<SweepPose> SweepPoseSeq;

    struct MapCloud
    {
        int points;
        float voxelM;
        FloatSeq xyz;             // 3 * points, world frame
        ByteSeq rgb;              // 3 * points
        FloatSeq temperatureC;    // NaN where unobserved
        int revision;
    };

    struct MapperStatus
    {
        int sweepsReceived;
        int keyframes;
        int loopClosures;
        int mapPoints;
        int revision;
        string mode;              // "icp", "odometry", "icp_odometry", "icp_odometry_loop"
        string lastError;
        int sweepsMapped;         // taken from the queue and mapped (or refused with lastError)
        int sweepsDropped;        // dropped because the queue was full (Mapper.QueueMax)
        int sweepsQueued;         // waiting to be mapped
    };

    interface MapUpdateTopic
    {
        void mapUpdated(int revision, int keyframes, int mapPoints);
    }

    interface Mapper
    {
        MapperStatus getStatus();
        ["marshaled-result"] idempotent MapCloud getMap() throws NotAvailable;
        idempotent KeyframePoseSeq getPoses();           // the keyframes only
        idempotent SweepPoseSeq getSweepPoses();         // every mapped sweep, in order of arrival
        RegistrationReport getLastReport() throws NotAvailable;
        // Writes the map as PLY or PCD by extension, inside the component's output folder only.
        void save(string fileName) throws InvalidArgument, NotAvailable;
        void reset();
    }
}
#endif
