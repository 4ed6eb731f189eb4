#pragma once
// The fused point: its flag bits and its file columns, the one definition that libs/fusion (which
// writes them), libs/mapping (which reads them), the experiments and the Slice conversion share.
// interfaces/RcFusion.ice repeats the flag values as Slice constants (FusedSweep::flags);
// tests/unit/fusion/test_schema.cpp checks that they are equal.
#include <array>
#include <cstdint>

namespace rc::io {

// Bits of a fused point's flags byte.
enum FusedFlag : uint8_t {
  FlagRgb = 1,          // rgb holds a colour seen by the RGB camera
  FlagTemperature = 2,  // temperature_c holds a valid temperature
  FlagOccluded = 4,     // in some camera's view, but hidden behind nearer surfaces in every view
                        // of that camera kind, so it got no value of that kind
  FlagGlancing = 8,     // seen by the thermal camera, but only at a glancing angle above the limit
  FlagTooFar = 16,      // seen by the thermal camera, but only beyond the distance limit
  FlagMixedEdge = 32,   // mixed return at a depth edge (conical beam): excluded from fusion
  FlagHot = 64,         // binarised map: temperature >= the hot threshold
  FlagThermalEdge = 128,  // the only thermal views straddled a temperature step (a pattern edge)
                          // and were rejected (ThermalEdgeMode::Reject): no temperature
};

// A temperature is valid only where the thermal ray met the surface within this angle of its
// normal (the thermography paper's 45 deg rule): the fusion's default (FusionConfig) and the rule
// a reader of fused sweeps applies to their "glancing" column (rc::reg::ImportOptions).
inline constexpr double kThermalMaxGlancingRad = 0.78539816339744830962;  // 45 deg

// The fused sweep PLY (docs/fusion-algorithms.md, "Fused sweep file"): the first header comment, then
// vertex x y z (odometry world frame, m) and red green blue (uchar), then these float columns in
// this order: xs ys zs (robot frame at the beam's stamp, m), temperature (degC, NaN = none),
// intensity, glancing (rad), dt (s since start_us), flags (FusedFlag bits), thermal_frame (-1 = none).
inline constexpr const char* kFusedPlyMagic = "rc-fused-sweep 1";
inline constexpr std::array<const char*, 9> kFusedPlyFloatColumns = {
    "xs", "ys", "zs", "temperature", "intensity", "glancing", "dt", "flags", "thermal_frame"};
enum FusedPlyColumn : int { kColXs, kColYs, kColZs, kColTemperature, kColIntensity, kColGlancing, kColDt, kColFlags, kColThermalFrame };

// The fused PCD (binary, 28 bytes a point): x y z (world, m), rgb (packed 0x00RRGGBB), temperature
// (degC), intensity, flags (FusedFlag bits).
inline constexpr const char* kFusedPcdFields = "x y z rgb temperature intensity flags";
inline constexpr const char* kFusedPcdSizes = "4 4 4 4 4 4 4";
inline constexpr const char* kFusedPcdTypes = "F F F U F F U";

}  // namespace rc::io
