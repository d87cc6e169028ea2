#pragma once
// Skipping out loud. Catch2 2.x has no skip, and a test case that returns early passes; so a test case that cannot
// check what it names (a device without fp64, no numpy, no xmllint, golden images being rewritten) calls skip()
// and returns. The run then ends with kSkipReturnCode unless something failed (catch_main.cpp), and ctest, which
// runs one test case per entry with SKIP_RETURN_CODE, lists the entry as skipped, never as passed.
// MORPHCL_REQUIRE_ALL=1 (set by CI, which installs every prerequisite) turns each skip into a failure.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <string>

namespace morphcl_test {

/// The exit code of a run in which a test case was skipped and none failed. A failure count that happens to
/// equal it is reported as kSkipReturnCode + 1 (catch_main.cpp), so that it always reads as a failure.
constexpr int kSkipReturnCode = 77;

/// Whether a test case of this run was skipped.
inline bool& any_skipped() {
  static bool skipped = false;
  return skipped;
}

/// The running test case cannot check what its name promises, for `reason`; the caller returns right after.
inline void skip(const std::string& reason) {
  const char* strict = std::getenv("MORPHCL_REQUIRE_ALL");
  if (strict != nullptr && std::string(strict) == "1") FAIL("MORPHCL_REQUIRE_ALL=1 and skipped: " << reason);
  WARN("SKIPPED: " << reason);
  any_skipped() = true;
}

}  // namespace morphcl_test
