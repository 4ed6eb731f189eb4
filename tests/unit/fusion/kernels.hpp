#pragma once
// The kernel set (rc::fusion::FuserKernels) every Fuser of the fusion tests runs: chosen on
// test_fusion's command line, --kernels=auto|generic|avx512 (test_main.cpp; default auto).
// tests/unit/fusion/CMakeLists.txt runs each test as it is and once more with --kernels=generic
// as generic_loops.*, so that the loops CPUs without AVX-512 run stay tested on machines with it.
#include <rc/fusion/fusion.hpp>

namespace fusion_test {

rc::fusion::FuserKernels kernels();

}  // namespace fusion_test
