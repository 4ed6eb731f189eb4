#pragma once
// The fuser's per-point kernels: the data they share with the passes (fuser_geometry.cpp,
// fuser_images.cpp) and the kernel table through which the passes call them.
//
// Two kernel sets, giving byte-identical output:
//  - generic (fuser_kernels.cpp): loops written so that GCC vectorises them, each cloned for
//    AVX-512, AVX2 and baseline x86-64 (target_clones, picked by the loader);
//  - AVX-512 (fuser_kernels_avx512.cpp, its own translation unit compiled with -mavx512f
//    -mavx512dq): the generic set with hand-written intrinsics for the six kernels that GCC
//    vectorises poorly (copyRun, blockSpheres, cullChunk, edgeMap, gridLine, withView).
// A Fuser picks one table when it is made (FuserKernels) and calls every kernel through it.
//
// This header is included by the AVX-512 translation unit, so it holds plain data and
// declarations only: no Eigen, no library headers with inline code (fusion.hpp, <vector>).
#include <cstddef>
#include <cstdint>
#include <limits>

namespace rc::fusion {
enum class FuserKernels;  // rc/fusion/fusion.hpp
}

namespace rc::fusion::detail {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kBlock = 16;      // points per culling block (consecutive points of one line)
constexpr size_t kGroup = 16;   // blocks per culling group (tested before its blocks)
constexpr int kRun = 256;       // most points projected per call (runs of visible blocks)
constexpr int kScratch = 64;    // scratch cells after each depth buffer (outside points spread over them)
constexpr size_t kChunkPts = 4096;  // points per chunk of the image passes (a whole number of blocks)
constexpr size_t kChunkBlocks = kChunkPts / kBlock;
static_assert(kChunkBlocks % 64 == 0, "a chunk's block bits start on a word");

// Per-point state bits while assigning (not output).
enum : uint8_t {
  kThInView = 1,
  kThVisible = 2,
  kThGlancing = 4,
  kThFar = 8,
  kThEdge = 16,
  kRgbInView = 32,
  kRgbVisible = 64,
};

// ---------------------------------------------------------------------------------------------
// Data the kernels read and write

// A camera prepared for projection: world -> camera as floats, intrinsics, the bounding box of
// the image in normalised undistorted coordinates (the frustum), the image size.
struct PreparedCamera {
  float R[9], t[3];  // p_c = R p_w + t
  float c[3];        // camera centre in world
  float fx, fy, cx, cy, k1, k2, p1, p2, k3;
  float xmin, xmax, ymin, ymax;  // normalised coordinates of the image (slightly enlarged)
  int width, height;
  float umax, vmax;  // width - 0.5, height - 0.5
  float zmin;        // nearest depth considered, m
};

// The camera frustum's four side planes P . (X, Y, Z) >= 0 (camera frame) and their norms L.
struct Frustum {
  float P[4][3], L[4];
};
Frustum frustumOf(const PreparedCamera& pc);

// Bounding spheres (structure of arrays).
struct Spheres {
  const float *x, *y, *z, *r;
};

struct PointsView {
  const float *px, *py, *pz, *nx, *ny, *nz;
  const int32_t* pid;  // p, or -(p + 1) for mixed returns
};

// A run of consecutive points whose culling blocks may be in view of the image.
struct Run {
  size_t a, e;
};

// The depth-buffer geometry of one image.
struct DepthGrid {
  float inv;  // 1 / cell size in pixels
  int gw;     // cells per row
  int dummy;  // index of the first of kScratch scratch cells (points outside the image write there)
};

// Per-image constants of the scoring pass.
struct ScoreArgs {
  float abs_tol, rel_tol, cell_rad, tie, cos_max_g, max_d, stamp_f;
  int32_t image, in_view, visible;
  int width;
  float umax_i, vmax_i;  // width - 1, height - 1 (as floats)
  DepthGrid grid;
  const float* zbuf;
  const uint32_t* edge;  // thermal, ThermalEdgeMode::Reject: bit set where a 2x2 neighbourhood spans a step
};

// The assignment state of one chunk's points (indexed from the chunk's first point), one block of
// memory: the scoring loop reaches every array from one pointer (separate pointers spilled).
struct ChunkState {
  struct View {
    float g[kChunkPts], dt[kChunkPts], u[kChunkPts], v[kChunkPts];  // glancing, |dt|, pixel of the best view
    int32_t image[kChunkPts];                                        // -1: none
  };
  int32_t state[kChunkPts];  // k* bits
  float min_g[kChunkPts];    // thermal: most frontal visible view's glancing angle (NaN: none)
  View th, rgb;
  uint32_t list[kChunkPts];  // finishChunk: the points with a best view
};

// The flags that explain a missing temperature or colour, counted per chunk.
struct FlagCounts {
  int32_t rgb = 0, temperature = 0, occluded = 0, glancing = 0, too_far = 0, edge = 0;
};

// Constants of one pose segment of a laser line (see Fuser::Impl::linePoints).
struct BeamArgs {
  float Ra[9], Rd[9], ta[3], td[3];  // T_world_robot at the segment's start and its change over it
  float m[9], tr[3];                 // robot <- joint
  float tl[3], axt[3], a[3], adt;    // joint axis a, T_joint_laser translation tl, a x tl, a . tl
  float u0, du;                      // beam b's fraction of the segment: u0 + b * du
};

// Where copyRun writes a run of beams with a return: the output columns and the fuser's own
// per-point arrays.
struct RunOut {
  float *xs, *xw, *qx, *qy, *qz, *tf, *inten;
  int64_t* stamps;
  int32_t* gidx;
};

// One line of the grid for gridLine (mixed returns and normals).
struct GridLineArgs {
  float ja, jr, dmax2;
  int none_jump, any_jump;  // mixed_no_return_is_jump, MixedEdgeRule::AnyJump (else Isolated)
  int el, er, ep, en;       // the neighbour exists (inside the grid)
};

// ---------------------------------------------------------------------------------------------
// The kernel table (what each kernel does: at its generic definition in fuser_kernels.cpp)

struct KernelTable {
  FuserKernels kind;  // Generic or Avx512

  // Geometry pass.
  void (*jointSeries)(const float* q, int n, double qm, double cm, double sm, float* cq, float* sq);
  void (*beamPoints)(const BeamArgs& g, int lo, int hi, const float* rr, const float* cq, const float* sq,
                     const float* vx, const float* vy, const float* vz, const float* avx, const float* avy,
                     const float* avz, const float* adv, float* orx, float* ory, float* orz, float* owx,
                     float* owy, float* owz);
  void (*copyRun)(int b, int e, size_t p, const RunOut& o, const float* lrx, const float* lry, const float* lrz,
                  const float* wx, const float* wy, const float* wz, const float* in, const int64_t* bo, int64_t t0,
                  int64_t start, int32_t base);
  void (*gridLine)(const GridLineArgs& G, int lo, int hi, const float* X, const float* Y, const float* Z,
                   const float* R, const float* PX, const float* PY, const float* PZ, const float* PR,
                   const float* NX, const float* NY, const float* NZ, const float* NR, uint8_t* mixed, float* onx,
                   float* ony, float* onz);
  void (*blockSpheres)(const float* x, const float* y, const float* z, size_t n, float* sx, float* sy, float* sz,
                       float* sr);

  // Image pass.
  void (*cullSpheres)(const PreparedCamera& pc, const Frustum& f, Spheres s, size_t n, uint8_t* out);
  void (*cullChunk)(const PreparedCamera& pc, const Frustum& f, Spheres groups, Spheres blocks, uint64_t* words);
  size_t (*splatRuns)(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr,
                      const DepthGrid& g, float* zb, uint64_t* any, int& marked);
  void (*edgeMap)(const float* T, int W, int H, float step_c, uint32_t* out, uint32_t* row);
  int (*scoreThermal)(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr,
                      const ScoreArgs& A, const float* tf, ChunkState* S);
  int (*scoreRgb)(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr, const ScoreArgs& A,
                  const float* tf, ChunkState* S);
  void (*explainFlags)(size_t m, const int32_t* st, const float* min_g, uint8_t* flags, float* glancing,
                       FlagCounts& out);
  size_t (*withView)(const int32_t* image, size_t m, uint32_t* list);
};

// The table a Fuser uses for `k`: Auto resolved (the CPU checked once per process), InvalidInput
// for Avx512 where it cannot run (avx512KernelsAvailable).
const KernelTable& selectKernels(FuserKernels k);

// The generic set (also where the AVX-512 kernels hand the rest of a call that does not fill a
// whole vector).
const KernelTable& genericKernels();
#if defined(__x86_64__)
// The hand-written kernels of the AVX-512 set (fuser_kernels_avx512.cpp; AVX-512F and DQ); the
// table itself, with the generic kernels for the rest, is in fuser_kernels.cpp.
namespace avx512 {
void copyRun(int b, int e, size_t p, const RunOut& o, const float* lrx, const float* lry, const float* lrz,
             const float* wx, const float* wy, const float* wz, const float* in, const int64_t* bo, int64_t t0,
             int64_t start, int32_t base);
void blockSpheres(const float* x, const float* y, const float* z, size_t n, float* sx, float* sy, float* sz,
                  float* sr);
void cullChunk(const PreparedCamera& pc, const Frustum& f, Spheres groups, Spheres blocks, uint64_t* words);
void edgeMap(const float* T, int W, int H, float step_c, uint32_t* out, uint32_t* row);
void gridLine(const GridLineArgs& G, int lo, int hi, const float* X, const float* Y, const float* Z, const float* R,
              const float* PX, const float* PY, const float* PZ, const float* PR, const float* NX, const float* NY,
              const float* NZ, const float* NR, uint8_t* mixed, float* onx, float* ony, float* onz);
size_t withView(const int32_t* image, size_t m, uint32_t* list);
// One line of smoothRanges (pipeline.cpp; called where avx512KernelsAvailable()): c the line's
// ranges, for pair k the ranges of its two lines (pa[k], pb[k], each at beam 0) and its beam offset
// db[k] (beam b pairs pa[k][b + db[k]] with pb[k][b - db[k]]), in the order the pairs are added;
// jump the per-beam same-surface limit; out the line's smoothed ranges (written at returns only).
void smoothLine(const float* c, int B, const float* const* pa, const float* const* pb, const int* db, int np,
                const float* jump, float* out);
}  // namespace avx512
#endif

}  // namespace rc::fusion::detail
