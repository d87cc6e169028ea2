#pragma once
// Private to the library: the bytes of the single-file animation formats (PC2, MDD, USDA, GLB), which FrameWriter
// writes frame by frame under a .part name. Layouts are described in README ("Outputs").
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "morphcl/frames.hpp"

namespace morphcl::detail {

/// PC2: char[12] "POINTCACHE2\0", int32 version 1, int32 points, float start_frame, float sample_rate,
/// int32 samples, all little-endian; the frames follow (frame k at byte 32 + 12 * points * k).
constexpr std::size_t kPc2HeaderBytes = 32;
std::string pc2_header(int n_vertices, int n_frames, double start_frame, double sample_rate);
/// Frame f of the block as float32 x y z per vertex, little-endian (z = 0 for 2-D frames).
void append_pc2_frame(std::string& out, const FrameBlock& block, int f);

/// MDD: big-endian int32 frames, int32 points, float times[frames] (seconds); the frames follow as big-endian
/// float32 x y z per vertex.
std::string mdd_header(int n_vertices, const std::vector<double>& times);
void append_mdd_frame(std::string& out, const FrameBlock& block, int f);

/// USDA: a layer with startTimeCode/endTimeCode/timeCodesPerSecond and one Mesh prim; its faces (a polygon is
/// one face of #V corners) and `point3f[] points.timeSamples = { code: [(x, y, z), ...], ... }`.
std::string usda_header(const Eigen::MatrixXi& faces, int n_vertices, bool polygon, double start_code, double end_code,
                        double fps);
void append_usda_frame(std::string& out, const FrameBlock& block, int f, double time_code);
std::string usda_footer();

/// GLB: keeps every frame (float32) and makes the whole glTF 2.0 binary at the end.
class GlbBuilder {
 public:
  GlbBuilder(const Eigen::MatrixXi& faces, int n_vertices, bool normals);
  ~GlbBuilder();
  GlbBuilder(const GlbBuilder&) = delete;
  GlbBuilder& operator=(const GlbBuilder&) = delete;
  void add_frame(const FrameBlock& block, int f, double seconds);
  int n_frames() const;
  /// The .glb file's bytes.
  std::string bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace morphcl::detail
