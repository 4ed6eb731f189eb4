// main of test_fusion: gtest's flags, then --kernels=auto|generic|avx512 (kernels.hpp).
#include "kernels.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace {

rc::fusion::FuserKernels g_kernels = rc::fusion::FuserKernels::Auto;

}  // namespace

rc::fusion::FuserKernels fusion_test::kernels() { return g_kernels; }

// The set the command line asked for is the one the tests' Fusers run.
TEST(Kernels, TheSelectedSetRuns) {
  const rc::fusion::Fuser f(rc::fusion::LaserRig{}, {}, fusion_test::kernels());
  switch (fusion_test::kernels()) {
    case rc::fusion::FuserKernels::Generic:
      EXPECT_EQ(f.kernels(), rc::fusion::FuserKernels::Generic);
      break;
    case rc::fusion::FuserKernels::Avx512:
      EXPECT_EQ(f.kernels(), rc::fusion::FuserKernels::Avx512);
      break;
    case rc::fusion::FuserKernels::Auto:
      EXPECT_EQ(f.kernels(), rc::fusion::avx512KernelsAvailable() ? rc::fusion::FuserKernels::Avx512
                                                                  : rc::fusion::FuserKernels::Generic);
      break;
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);  // removes the --gtest_* flags
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--kernels=auto") {
      g_kernels = rc::fusion::FuserKernels::Auto;
    } else if (a == "--kernels=generic") {
      g_kernels = rc::fusion::FuserKernels::Generic;
    } else if (a == "--kernels=avx512") {
      g_kernels = rc::fusion::FuserKernels::Avx512;
    } else {
      std::fprintf(stderr, "test_fusion: unknown argument %s (--kernels=auto|generic|avx512)\n", a.c_str());
      return 2;
    }
  }
  return RUN_ALL_TESTS();
}
