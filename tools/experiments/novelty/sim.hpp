#pragma once
// Simulated maps for the novelty experiment and benchmark: the Robex's three stops of
// etc/scenes/novelty-*.path, a full nodding sweep at each (UTM-30LX on the nodding rig of
// etc/rigs/nodding.conf), every point labelled with the primitive it hit (the ground truth).
#include <rc/simulation/scene.hpp>

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rc::novelty_exp {

struct LabelledCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<int> primitive;  // per point, index into the scene's primitives
};

struct SweepSettings {
  int lines_per_stop = 150;      // lines over the tilt range -1.5 .. 1.5 rad
  double noise_sigma_m = 0.01;   // range noise
  int sub_rays = 3;
  uint64_t seed = 1;
};

// Three stops (as the path files): (-1.5, -1, 0 deg), (0, -1, 0 deg), (1, -1.4, -21.8 deg).
LabelledCloud simulateMap(const std::shared_ptr<const rc::sim::Scene>& scene, const SweepSettings& s);

// Cache: a binary file (magic, n, xyz floats, labels) under a folder; simulated when missing.
LabelledCloud cachedMap(const std::string& scene_path, const std::string& cache_dir, const SweepSettings& s);

// A rigid error like a mapper's residual: rotation angle in [rot_min, rot_max] deg about a random
// axis through the origin, translation of [t_min, t_max] m in a random direction.
Eigen::Isometry3d registrationError(uint64_t seed, double rot_min_deg, double rot_max_deg, double t_min_m,
                                    double t_max_m);

}  // namespace rc::novelty_exp
