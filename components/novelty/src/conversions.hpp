#pragma once
// Slice <-> library types for the novelty component (the only file that sees both).
#include <RcNovelty.h>
#include <rc/novelty/detector.hpp>

#include <string>

namespace rc::novelty_component {

// Flat xyz (3 n floats) to points; throws rc::InvalidArgument naming `argument` when the length
// is not a multiple of 3, or fewer than 50 points, or a value is not finite.
rc::novelty::Points pointsFromXyz(const rc::FloatSeq& xyz, const std::string& argument);
rc::NoveltyReport reportToSlice(const rc::novelty::DetectionResult& r, int64_t stamp_us, size_t reference_points,
                                size_t current_points);
// A file name inside the data folder: relative, no "..", ending in .ply or .pcd; throws
// rc::InvalidArgument otherwise. Returns the joined path.
std::string dataFile(const std::string& data_dir, const std::string& name);

}  // namespace rc::novelty_component
