// Device-versus-reference comparison of frame blocks.
#include "morphcl/check.hpp"

#include <cmath>
#include <cstdio>

namespace morphcl {

void Discrepancy::merge(const Discrepancy& other) {
  if (other.max_abs > max_abs || (frame < 0 && other.frame >= 0)) {
    max_abs = other.max_abs;
    frame = other.frame;
    vertex = other.vertex;
    coord = other.coord;
    device_value = other.device_value;
    reference_value = other.reference_value;
  }
  if (other.scale > scale) scale = other.scale;
  compared += other.compared;
  finite = finite && other.finite;
}

std::string Discrepancy::describe() const {
  if (frame < 0) return "nothing compared";
  char text[320];
  std::snprintf(text, sizeof text,
                "max abs error %.3g, max rel error %.3g (of max |reference| %.3g) at frame %d, vertex %d, coordinate %c "
                "(device %.9g, reference %.17g)%s",
                max_abs, relative(), scale, frame + 1, vertex, "xyz"[coord < 0 ? 0 : coord], device_value,
                reference_value, finite ? "" : "; the device produced NaN or Inf");
  return text;
}

Discrepancy compare(const FrameBlock& block, const double* reference) {
  Discrepancy d;
  for (int f = 0; f < block.n_frames; ++f)
    for (int i = 0; i < block.n_vertices; ++i)
      for (int c = 0; c < block.dim; ++c) {
        const double got = block.at(f, i, c);
        const double want = reference[(static_cast<std::size_t>(f) * block.n_vertices + i) * block.dim + c];
        // A NaN or Inf from the device counts as an infinite error, so it is always reported.
        const bool bad = !std::isfinite(got);
        const double err = bad ? HUGE_VAL : std::abs(got - want);
        if (bad) d.finite = false;
        if (std::abs(want) > d.scale) d.scale = std::abs(want);
        if (d.frame < 0 || err > d.max_abs) {
          d.max_abs = err;
          d.frame = block.first_frame + f;
          d.vertex = i;
          d.coord = c;
          d.device_value = got;
          d.reference_value = want;
        }
        ++d.compared;
      }
  return d;
}

}  // namespace morphcl
