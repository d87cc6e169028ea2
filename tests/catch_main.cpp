// Catch's main, with one addition: a run in which a test case was skipped (test_skip.hpp) and none failed exits
// with kSkipReturnCode, which ctest reports as a skip.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "test_skip.hpp"

int main(int argc, char* argv[]) {
  const int result = Catch::Session().run(argc, argv);
  if (result != 0) return result == morphcl_test::kSkipReturnCode ? morphcl_test::kSkipReturnCode + 1 : result;
  return morphcl_test::any_skipped() ? morphcl_test::kSkipReturnCode : 0;
}
