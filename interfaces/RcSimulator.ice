// The simulator's interfaces: simulated hardware for the embedded components' `sim` drivers,
// and ground truth for tests and experiments.
#ifndef RC_SIMULATOR_ICE
#define RC_SIMULATOR_ICE
#include <RcCommon.ice>
#include <RcCamera.ice>
#include <RcOdometry.ice>
module rc
{
    module simhw
    {
        // One raw 2D scan as a laser gives it (no actuator angle).
        struct RawScan
        {
            long seq;
            long stampUs;      // time of beam 0, simulator clock
            FloatSeq rangesM;  // 0 = no return
            FloatSeq intensities;
            // Multi-echo (Laser.MultiEcho; empty otherwise), as rc::LaserLine's echo columns.
            ByteSeq echoCounts;
            FloatSeq echoRangesM;
            FloatSeq echoIntensities;
        };
        sequence<RawScan> RawScanSeq;

        struct LaserSpec
        {
            string model;
            int beams;
            float angleMinRad;
            float angleStepRad;
            float beamTimeS;
            float linePeriodS;
            float rangeMinM;
            float rangeMaxM;
        };

        interface SimLaser
        {
            LaserSpec getSpec();
            // Scans with seq > afterSeq; waits up to waitMs for at least one.
            RawScanSeq getScans(long afterSeq, int waitMs);
        }

        struct EncoderReading
        {
            long stampUs;
            double angleRad;   // quantised to the encoder resolution; unwrapped for a rotating table
        };
        sequence<EncoderReading> EncoderReadingSeq;

        struct ActuatorSpec
        {
            string kind;           // "nodding" (bounded) or "rotating" (continuous)
            float minAngleRad;
            float maxAngleRad;
            float maxSpeedRadS;
            float maxAccelRadS2;
            float encoderResolutionRad;
            float readingPeriodS;
        };

        interface SimActuator
        {
            ActuatorSpec getSpec();
            // Go to angle at speed and stop there.
            void moveTo(float angleRad, float speedRadS) throws InvalidArgument;
            // Oscillate between two angles at speed (nodding), reversing with the acceleration limit.
            void sweep(float minAngleRad, float maxAngleRad, float speedRadS) throws InvalidArgument;
            // Run at constant speed (rotating table); negative speed turns the other way.
            void spin(float speedRadS) throws InvalidArgument;
            void halt();
            // Readings with stamp > afterUs (readings are kept for a few seconds).
            EncoderReadingSeq getReadings(long afterUs);
        }

        // The simulated RGB camera: frames rendered at their exposure time, simulator clock.
        interface SimCamera
        {
            CameraIntrinsics getIntrinsics();
            // The newest frame with frameId > afterId, waiting up to waitMs for one.
            RgbFrame getFrame(long afterId, int waitMs) throws NotAvailable;
        }

        // The simulated thermal camera on its pan table.
        interface SimThermal
        {
            CameraIntrinsics getIntrinsics();
            ThermalFrame getFrame(long afterId, int waitMs) throws NotAvailable;
            void setPan(float angleRad, float speedRadS) throws InvalidArgument;
            // Swings the table between minRad and maxRad at speedRadS until the next command.
            void sweepPan(float minRad, float maxRad, float speedRadS) throws InvalidArgument;
            PanStatus getPanStatus();
        }

        // Raw base sensors as the robot's board reads them.
        struct WheelReading
        {
            long stampUs;
            long leftTicks;        // cumulative encoder counts
            long rightTicks;
            double gyroX; double gyroY; double gyroZ;   // rad/s, robot frame
        };
        sequence<WheelReading> WheelReadingSeq;

        struct BaseSpec
        {
            double wheelRadiusM;
            double axisLengthM;
            int ticksPerRev;
            double maxAdvMS;
            double maxRotRadS;
            double readingPeriodS;
        };

        interface SimBase
        {
            BaseSpec getSpec();
            // Commanded speeds (m/s, rad/s); the simulated base accelerates to them.
            void setSpeed(float advMS, float rotRadS) throws InvalidArgument;
            WheelReadingSeq getReadings(long afterUs);
        }

        struct SimStatus
        {
            long nowUs;
            double timeScale;
            string scene;
            long scansProduced;        // laser lines made since the start
            long rgbFramesMade;        // frames rendered (0 when the camera is disabled)
            long thermalFramesMade;
            long framesSkipped;        // frames of either camera not rendered: it fell behind (0 under a paced clock)
            long heldUs;               // simulated time the paced clock held, waiting for the sensors
            long scansExpired;         // laser scans a client asked for after they left the kept history: lost unread
            long framesExpired;        // the same for either camera's frames
        };

        // The world-frame bounds of a named object of the scene (a victim's primitives
        // "v1/torso", "v1/head", ... together), m.
        struct ObjectBox
        {
            string name;
            double minX; double minY; double minZ;
            double maxX; double maxY; double maxZ;
            int primitives;
        };
        sequence<ObjectBox> ObjectBoxSeq;

        interface SimControl
        {
            SimStatus getStatus();
            // The true pose of the laser frame in the world at a stamp (for tests).
            Pose getLaserPose(long stampUs) throws NotAvailable;
            // The true pose of the robot in the world at a stamp (for tests and experiments).
            Pose getRobotPose(long stampUs) throws NotAvailable;
            // The true pose of a camera's optical frame (OpenCV: x right, y down, z forward) in the
            // world at a stamp; camera is "rgb" or "thermal" (with its pan angle at that stamp).
            Pose getCameraPose(string camera, long stampUs) throws NotAvailable, InvalidArgument;
            // Distance from each world point (x, y, z triples) to the nearest scene surface (for
            // tests), m; NaN for a non-finite point. A length that is not a multiple of 3 is refused.
            FloatSeq distanceToSurfaces(FloatSeq xyz) throws InvalidArgument;
            // Every named object of the scene with its bounds (for scoring against the truth).
            ObjectBoxSeq getObjectBoxes();
            // Paused, simulated time stands still (Simulator.StartPaused starts so): a client sets
            // everything up (sweeps, pan patterns) and resumes, so a run does not depend on how
            // long the components took to start.
            void setPaused(bool paused);
            // Pauses exactly at stampUs (simulated time), so a run ends at the same instant
            // whatever the client's timing.
            void pauseAt(long stampUs);
        }
    }
}
#endif
