#pragma once
// The steps of pipeline.cpp as fuseSweep (stream_fusion.cpp) runs them: the chunked fusion without
// its binarisation, which fuseSweep does once, after the partial footprints.
#include <rc/fusion/pipeline.hpp>

#include <utility>
#include <vector>

namespace rc::fusion::detail {

// fuseChunked without the binarisation: no FlagHot, hot_threshold_c NaN.
FusedCloud fuseChunkedUnbinarised(Fuser& fuser, const SweepData& sweep, const PoseBuffer& poses,
                                  const std::vector<const RgbImage*>& rgb,
                                  const std::vector<const ThermalImage*>& thermal, const ChunkConfig& cfg,
                                  FusionStats* stats);
FusedCloud fuseChunkedUnbinarised(const FuseFunction& fuse, const ThermalAgainFunction& again,
                                  const SweepData& sweep, const PoseBuffer& poses,
                                  const std::vector<const RgbImage*>& rgb,
                                  const std::vector<const ThermalImage*>& thermal, const ChunkConfig& cfg,
                                  FusionStats* stats);
// binarise(out, hot_threshold_c, hot); too few temperatures for the automatic threshold: no point
// hot (FlagHot as it was, which fuseChunkedUnbinarised leaves clear).
void binariseSweep(FusedCloud& out, float hot_threshold_c, const HotThresholdConfig& hot);
// flagPartialFootprints, recording each point it takes a temperature from (index, temperature), in
// point order, in *stripped if given.
size_t flagPartialFootprints(FusedCloud& cloud, const SweepData& sweep, const FootprintConfig& cfg,
                             std::vector<std::pair<size_t, float>>* stripped);

}  // namespace rc::fusion::detail
