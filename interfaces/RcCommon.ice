// The project's own base types: SI units (m, rad, s, degC), stamps in 64-bit microseconds.
#ifndef RC_COMMON_ICE
#define RC_COMMON_ICE
module rc
{
    ["cpp:array"] sequence<float> FloatSeq;
    ["cpp:array"] sequence<double> DoubleSeq;
    ["cpp:array"] sequence<long> LongSeq;
    ["cpp:array"] sequence<int> IntSeq;
    ["cpp:array"] sequence<byte> ByteSeq;
    sequence<string> StringSeq;

    // A call whose arguments are wrong: names the argument and says why.
    exception InvalidArgument
    {
        string argument;
        string reason;
    };
    // The device (or the simulator standing in for it) cannot serve the call now.
    exception HardwareFailed
    {
        string reason;
    };
    // Nothing to return yet (e.g. no complete sweep so far).
    exception NotAvailable
    {
        string reason;
    };

    // A rigid transform, row-major 3x4 [R | t], metres.
    struct Pose
    {
        double m00; double m01; double m02; double tx;
        double m10; double m11; double m12; double ty;
        double m20; double m21; double m22; double tz;
    };
}
#endif
