#pragma once
// Fuser::Impl: what a Fuser keeps between sweeps, grouped by the pass that owns it, and the
// passes themselves:
//   fuser.cpp           the public API, input checks, fuse() = geometry + images + binarise
//   fuser_geometry.cpp  poses per beam, points, mixed returns, normals, culling spheres
//   fuser_images.cpp    per image: culling, depth buffer, scoring, best view; sampling, flags
// Both passes call their per-point loops through the kernel table chosen at construction
// (fuser_kernels.hpp). Scratch memory is kept, so a stream of sweeps allocates (almost) nothing.
#include "fuser_kernels.hpp"

#include <rc/fusion/fusion.hpp>

#include <array>
#include <memory>
#include <utility>
#include <vector>

namespace rc::fusion {
namespace detail {

// ---------------------------------------------------------------------------------------------
// Helpers of both passes (fuser_kernels.cpp; one version only)

// The runs of points of the blocks whose bits are set (bit i of words[0, nw) = block b0 + i),
// relative to point `origin`, at most max_pts points each (0: no limit); the last block ends at
// point n. Returns the number of points in the runs.
size_t bitRuns(const uint64_t* words, size_t nw, size_t b0, size_t n, size_t origin, size_t max_pts,
               std::vector<Run>& runs);

// Bounding spheres (structure of arrays).
struct SphereArrays {
  std::vector<float> x, y, z, r;
  Spheres at(size_t k) const { return {x.data() + k, y.data() + k, z.data() + k, r.data() + k}; }
};
// Spheres holding every `per` consecutive spheres of `in` (from their bounding box).
void enclose(const SphereArrays& in, size_t per, SphereArrays& out);

// ---------------------------------------------------------------------------------------------
// Geometry pass

// Per beam of a line (rebuilt when the beam count or angles change): v = R_jl [cos a_b, sin a_b, 0]
// and its Rodrigues parts a x v, a . v (a: the joint axis).
struct BeamTable {
  int beams = -1;
  double angle_min_rad = 0, angle_step_rad = 0;
  std::vector<float> vx, vy, vz, avx, avy, avz, adv;
};

// One laser line: joint cos/sin and robot-frame point of every beam, the beams' stamp offsets,
// and the segments over which the pose is interpolated linearly.
struct LineScratch {
  std::vector<float> cq, sq, rx, ry, rz;
  std::vector<int64_t> beam_offset_us;                // beam b at the line's stamp + this (same for all lines)
  std::vector<int64_t> breaks;                        // odometry stamps inside the line, and its ends
  std::vector<std::pair<int64_t, Isometry3d>> knots;  // segment ends and T_world_robot there
};

// The sweep grid (lines x beams, line-major): world point and range of every beam (range NaN
// where there is no return), for mixed returns and normals.
struct GridScratch {
  std::vector<float> x, y, z, r;
};

// Per point of the cloud (structure of arrays): written by the geometry pass, read by the image
// pass.
struct PointScratch {
  std::vector<float> x, y, z;     // world
  std::vector<float> nx, ny, nz;  // world normals (NaN: none)
  std::vector<uint8_t> mixed;     // mixed return (MixedEdgeRule)
  std::vector<int32_t> pid;       // p, or -(p + 1) for mixed returns
  std::vector<float> tf;          // beam stamp - sweep start, us (float: best-view time ties)
  double spacing_rad = 0;         // angular point spacing of the sweep (for the depth buffer)
  std::vector<float> normals3;    // interleaved, for Fuser::normals() (built on its first call)
  bool normals3_ready = true;

  PointsView view(size_t a) const {
    return {x.data() + a, y.data() + a, z.data() + a, nx.data() + a, ny.data() + a, nz.data() + a, pid.data() + a};
  }
};

// Culling spheres: of blocks of kBlock consecutive points (padded to whole chunks with spheres
// that are never in view: radius -1e30), of groups of kGroup blocks, of chunks.
struct CullingSpheres {
  SphereArrays blocks, groups, chunks;
  size_t nblocks = 0;  // blocks with points
};

// ---------------------------------------------------------------------------------------------
// Image pass

// Normalised-coordinate bounds of an image (from its border, undistorted): cached per model.
struct ModelInfo {
  CameraModel model;
  float xmin, xmax, ymin, ymax;
};

// The validated camera models seen recently (at most 17).
struct ModelCache {
  std::vector<ModelInfo> models;
  // Validates a model not seen before (InvalidInput naming `who`) and caches its bounds.
  const ModelInfo& get(const CameraModel& m, const char* who);
};

// One image to fuse (not pruned, pose known): its camera, depth buffer and scoring constants.
struct ImageJob {
  PreparedCamera pc;
  int image;
  bool thermal;
  const float* temperature;  // thermal
  ScoreArgs A;               // zbuf and edge set once the buffers are allocated
  size_t zoff, eoff;         // offsets in zbufs / edges
  size_t inside;             // points inside the image (pass 1)
  bool used;                 // improved some point (pass 2)
};

// An image kept in this sweep (frame pruning): pose, model, kind.
struct KeptImage {
  Isometry3d T;
  const CameraModel* model;
  bool thermal;
};

// An image's data as finishChunk reads it (no reloads through the image objects after each byte
// store).
struct ImageRef {
  const void* data;
  int W, H;
  int32_t frame_id;
};

struct ImageScratch {
  std::vector<ImageJob> jobs;
  std::vector<KeptImage> kept;
  std::vector<float> zbufs;                          // every job's depth buffer, one after the other
  std::vector<uint64_t> any;                         // per job, a bit per block: a point to test (pass 1 -> 2)
  size_t job_words = 0;                              // words of `any` per job
  std::vector<uint8_t> chunk_mask;                   // per job and chunk: may be in view
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (chunk, job) with a point to test, chunk-major
  std::vector<Run> runs;                             // of the current chunk and image
  std::array<uint64_t, kChunkBlocks / 64> block_bits;  // culling result of the current chunk and image
  std::vector<uint32_t> edges;                       // edge maps (ThermalEdgeMode::Reject), a bit per pixel
  std::vector<uint32_t> edge_row;
  std::unique_ptr<ChunkState> chunk;                 // the current chunk's assignment state
  std::vector<ImageRef> rgb_refs, th_refs;           // finishChunk's view of the images
};

}  // namespace detail

struct Fuser::Impl {
  LaserRig rig;
  FusionConfig cfg;
  FusionStats stats;
  const detail::KernelTable* kernels = nullptr;  // chosen once, when the Fuser is made

  detail::BeamTable beam_table;
  detail::LineScratch line;
  detail::GridScratch grid;
  detail::PointScratch pts;
  detail::CullingSpheres spheres;
  detail::ImageScratch img;
  detail::ModelCache models;
  // Where the passes write the sweep's points in the output cloud: point p at ob + p (fuseAppend;
  // 0 otherwise).
  size_t ob = 0;
  // fuseAppend: the output's points it overwrites before the ones it appends (kept aside and put
  // back).
  FusedCloud saved;
  // The last fuseAppend, for fuseThermalFallback: its geometry (pts, spheres) is still the
  // Fuser's; its points [before, before + kept) are out's [at, at + kept). `valid` is cleared by
  // every geometry pass and set by a fuseAppend that succeeded.
  struct LastAppend {
    bool valid = false;
    size_t at = 0, before = 0, kept = 0;
    FusedCloud part;  // the fallback's image pass over all of the sweep's points (image columns only)
  } last_append;

  // fuser.cpp
  void checkImages(const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal);
  // geometry() and images() into out from point ob on, then (hot) the binarisation.
  void passes(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
              const std::vector<const ThermalImage*>& thermal, FusedCloud& out, bool hot);
  void fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
            const std::vector<const ThermalImage*>& thermal, FusedCloud& out);

  size_t fuseAppend(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                    const std::vector<const ThermalImage*>& thermal, int first_line, int end_line, int32_t grid_offset,
                    FusedCloud& out);
  size_t fuseThermalFallback(const PoseBuffer& poses, const std::vector<const ThermalImage*>& thermal, FusedCloud& out);

  // fuser_geometry.cpp: the cloud's points (every column but colour and temperature), mixed
  // returns, normals and the culling spheres.
  size_t returns(const SweepData& s, size_t k0, size_t k1) const;  // beams with a return in cells [k0, k1)
  void geometry(const SweepData& s, const PoseBuffer& poses, FusedCloud& out);
  void beamTable(const SweepData& s);
  void lineTrig(const float* q, int beams);
  void lineKnots(const SweepData& s, const PoseBuffer& poses, int l, const Isometry3d& T_start, double max_seg_rad,
                 double bt_us);
  void linePoints(const SweepData& s, int l, const detail::BeamArgs& joint, double bt_us);
  size_t compactLine(const SweepData& s, int l, size_t p, FusedCloud& out);
  void edgesAndNormals(const SweepData& s, FusedCloud& out);
  void wideNormals(const SweepData& s);
  void spacingAndBlocks(const SweepData& s, FusedCloud& out);

  // fuser_images.cpp: colour, temperature, frames, glancing angles and the flags that explain
  // missing values, for every point of the cloud geometry() made (pts: the points ob on of out;
  // out's image columns and header are read and written, its geometry columns not).
  // Points [score_lo, score_hi) only are scored and sampled (the others' image columns are then
  // not meaningful); the depth buffers hold every point.
  void images(const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
              const std::vector<const ThermalImage*>& thermal, FusedCloud& out, size_t score_lo = 0,
              size_t score_hi = SIZE_MAX);
  template <class Image>
  void collectJobs(const std::vector<const Image*>& ims, bool thermal, size_t& pruned, const char* what,
                   const PoseBuffer& poses, const FusedCloud& out);
  bool cameraPose(int64_t stamp, const Isometry3d& T_robot_camera, const std::optional<Isometry3d>& T_world_camera,
                  const PoseBuffer& poses, const FusedCloud& out, Isometry3d& T) const;
  bool duplicate(const Isometry3d& T, const CameraModel* m, bool thermal);
  int cellPx(const detail::PreparedCamera& pc) const;
  void depthBuffers(size_t n, size_t chunks);
  void cull(const detail::PreparedCamera& pc, size_t n, size_t b0);
  void edgeMaps();
  void scoreAndSample(size_t n, size_t chunks, const std::vector<const RgbImage*>& rgb,
                      const std::vector<const ThermalImage*>& thermal, FusedCloud& out, size_t lo, size_t hi);
  void finishChunk(FusedCloud& out, size_t a0, size_t m);
};

}  // namespace rc::fusion
