// The `novelty` component: what changed between a reference map and the current one
// (Gaussian mixtures compared by Earth Mover's Distance), with a superquadric per object.
#ifndef RC_NOVELTY_ICE
#define RC_NOVELTY_ICE
#include <RcCommon.ice>
module rc
{
    struct Superquadric
    {
        double a1; double a2; double a3;   // semi-axes, m
        double e1; double e2;              // shape exponents
        Pose worldFromObject;
        double residual;                   // RMS of the radial distance to the surface, m
    };

    struct Novelty
    {
        int id;
        bool appeared;                     // false: disappeared (in the reference, not now)
        int points;
        double cx; double cy; double cz;   // centroid, world frame, m
        FloatSeq xyz;                      // 3 * points
        Superquadric shape;
    };
    sequence<Novelty> NoveltySeq;

    struct NoveltyReport
    {
        long stampUs;
        int referencePoints;
        int currentPoints;
        int referenceComponents;
        int currentComponents;
        double emd;
        double seconds;
        NoveltySeq novelties;
    };

    interface NoveltyTopic
    {
        void noveltiesDetected(NoveltyReport report);
    }

    interface NoveltyDetector
    {
        // Reference and current as flat xyz (3 * n, m).
        void setReference(FloatSeq xyz) throws InvalidArgument;
        void setReferenceFromFile(string fileName) throws InvalidArgument;   // PLY/PCD in the data folder
        void captureReferenceFromMapper() throws NotAvailable;
        NoveltyReport detect(FloatSeq xyz) throws InvalidArgument, NotAvailable;
        NoveltyReport detectFromMapper() throws NotAvailable;
        NoveltyReport getLastReport() throws NotAvailable;
    }
}
#endif
