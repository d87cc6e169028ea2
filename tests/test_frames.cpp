// The finiteness check of frame blocks (frames.hpp), which stops a run before it writes a frame that overflowed.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "morphcl/frames.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

template <typename Real>
FrameBlock block_of(std::vector<Real>& values, int first_frame, int n_frames, int n_vertices, int dim) {
  FrameBlock block;
  block.first_frame = first_frame;
  block.n_frames = n_frames;
  block.n_vertices = n_vertices;
  block.dim = dim;
  if constexpr (sizeof(Real) == 4) block.f32 = values.data();
  else block.f64 = values.data();
  return block;
}

template <typename Real>
void check_finds_each_bad_value(unsigned seed) {
  INFO("seed " << seed << ", " << (sizeof(Real) == 4 ? "float" : "double"));
  std::mt19937 rng(seed);
  const Real bads[] = {std::numeric_limits<Real>::infinity(), -std::numeric_limits<Real>::infinity(),
                       std::numeric_limits<Real>::quiet_NaN()};
  for (const int n_vertices : {1, 7, 93}) {
    for (const int n_frames : {1, 3, 17}) {
      for (const int dim : {2, 3}) {
        // Large but finite values, the largest included: only Inf and NaN count.
        std::uniform_real_distribution<double> value(-1, 1);
        std::vector<Real> values(static_cast<std::size_t>(n_frames) * n_vertices * dim);
        for (auto& v : values) v = static_cast<Real>(value(rng)) * std::numeric_limits<Real>::max();
        values.back() = std::numeric_limits<Real>::max();
        values.front() = std::numeric_limits<Real>::denorm_min();
        const int first_frame = static_cast<int>(rng() % 50);
        INFO(n_vertices << " vertices, " << n_frames << " frames, dim " << dim << ", first frame " << first_frame);
        CHECK(!first_non_finite(block_of(values, first_frame, n_frames, n_vertices, dim)));
        // One bad value at a random place, then a second one after it: the first is reported.
        const std::size_t at = rng() % values.size();
        const Real bad = bads[rng() % 3];
        values[at] = bad;
        if (at + 1 < values.size()) values[at + 1 + rng() % (values.size() - at - 1)] = bads[0];
        const auto found = first_non_finite(block_of(values, first_frame, n_frames, n_vertices, dim));
        REQUIRE(found);
        const std::size_t per_frame = static_cast<std::size_t>(n_vertices) * dim;
        CHECK(found->frame == first_frame + static_cast<int>(at / per_frame));
        CHECK(found->vertex == static_cast<int>(at % per_frame / dim));
        CHECK(found->coordinate == static_cast<int>(at % dim));
        if (std::isnan(bad)) CHECK(std::isnan(found->value));
        else CHECK(found->value == static_cast<double>(bad));
      }
    }
  }
}

}  // namespace

TEST_CASE("frames: the finiteness check finds the first Inf or NaN of a block and only those", "[frames]") {
  check_finds_each_bad_value<float>(test_seed(11));
  check_finds_each_bad_value<double>(test_seed(12));
  // An empty block has nothing to find.
  std::vector<float> none;
  CHECK(!first_non_finite(block_of(none, 0, 0, 5, 3)));
}
