// AsyncFrameWriter: the same files as FrameWriter, its errors in order, nothing finished-looking after a failure,
// and a queue whose memory does not grow with the frame count.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <new>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "morphcl/io/io.hpp"
#include "test_tempdir.hpp"
#include "test_util.hpp"

namespace {
/// Armed with a size, the next array allocation of at least that many bytes throws std::bad_alloc, once: how a
/// queue slot fails to fill. 0: disarmed.
std::atomic<std::size_t> fail_array_new_from{0};
}  // namespace

// The replaceable array forms, on malloc and free (as the default ones are), with the one-shot failure above.
void* operator new[](std::size_t bytes) {
  std::size_t from = fail_array_new_from.load();
  if (from != 0 && bytes >= from && fail_array_new_from.compare_exchange_strong(from, 0)) throw std::bad_alloc();
  if (void* p = std::malloc(bytes ? bytes : 1)) return p;
  throw std::bad_alloc();
}
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace fs = std::filesystem;
using morphcl::AsyncFrameWriter;
using morphcl::Error;
using morphcl::Exit;
using morphcl::FrameBlock;
using morphcl::FrameWriter;
using morphcl::OutputSpec;
using morphcl::Shape;
using morphcl_test::require_error;
using morphcl_test::test_seed;

namespace {

// A directory of its own per test, named after this file.
struct TempDir : morphcl_test::TempDir {
  TempDir() : morphcl_test::TempDir("async") {}
};

using morphcl_test::read_bytes;

/// A strip of n vertices (n >= 3 gives n - 2 triangles), random positions.
Shape random_strip(std::mt19937& rng, int n_vertices) {
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  Shape s;
  s.V.resize(n_vertices, 3);
  for (int i = 0; i < n_vertices; ++i)
    for (int c = 0; c < 3; ++c) s.V(i, c) = u(rng);
  s.F.resize(std::max(0, n_vertices - 2), 3);
  for (int t = 0; t + 2 < n_vertices; ++t) s.F.row(t) << t, t + 1, t + 2;
  return s;
}

/// n_frames random frames (and normals) of n_vertices, in both precisions.
struct Frames {
  int n_frames = 0, n_vertices = 0;
  std::vector<float> f32, normals_f32;
  std::vector<double> f64, normals_f64;

  Frames(std::mt19937& rng, int frames, int vertices) : n_frames(frames), n_vertices(vertices) {
    std::uniform_real_distribution<double> u(-100.0, 100.0);
    const std::size_t n = static_cast<std::size_t>(frames) * vertices * 3;
    for (std::size_t k = 0; k < n; ++k) {
      f64.push_back(u(rng));
      normals_f64.push_back(u(rng) / 100.0);
    }
    f32.assign(f64.begin(), f64.end());
    normals_f32.assign(normals_f64.begin(), normals_f64.end());
  }

  FrameBlock block(int first, int count, bool f32_values, bool normals) const {
    FrameBlock b;
    b.first_frame = first;
    b.n_frames = count;
    b.n_vertices = n_vertices;
    const std::size_t at = static_cast<std::size_t>(first) * n_vertices * 3;
    if (f32_values) {
      b.f32 = f32.data() + at;
      if (normals) b.normals_f32 = normals_f32.data() + at;
    } else {
      b.f64 = f64.data() + at;
      if (normals) b.normals_f64 = normals_f64.data() + at;
    }
    return b;
  }
};

/// Random block lengths (1..max_block) covering n_frames.
std::vector<int> random_blocks(std::mt19937& rng, int n_frames, int max_block) {
  std::uniform_int_distribution<int> len(1, max_block);
  std::vector<int> out;
  for (int done = 0; done < n_frames;) {
    out.push_back(std::min(len(rng), n_frames - done));
    done += out.back();
  }
  return out;
}

/// Writes every block of `frames` with W, returns the paths finish() gives.
template <class Writer>
std::vector<std::string> write_all(Writer& writer, const Frames& frames, const std::vector<int>& blocks, bool f32,
                                   bool normals) {
  int first = 0;
  for (const int count : blocks) {
    writer.write(frames.block(first, count, f32, normals));
    first += count;
  }
  return writer.finish();
}

}  // namespace

TEST_CASE("async writer: the same bytes as FrameWriter for every format, size and queue length", "[io][async]") {
  const unsigned seed = test_seed(9101);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  for (const int n_vertices : {1, 7, 93}) {
    for (const int n_frames : {1, 3, 17}) {
      const Shape mesh = random_strip(rng, n_vertices);
      const Frames frames(rng, n_frames, n_vertices);
      const auto blocks = random_blocks(rng, n_frames, 5);
      for (const char* format : {"npy", "pc2", "mdd", "usda", "ply", "obj", "off"}) {
        for (const bool f32 : {true, false}) {
          const bool normals = std::string(format) == "ply" || (std::string(format) == "obj" && !f32);
          // Slots of one byte: every block goes in pieces of one frame.
          for (const auto& [queue, slot_bytes] :
               {std::pair<int, std::size_t>{1, 1}, {2, 1}, {2, 1 << 20}, {3, 1 << 20}}) {
            INFO(format << ", " << n_vertices << " vertices, " << n_frames << " frames, f32 " << f32 << ", queue "
                        << queue << ", slot " << slot_bytes << " bytes");
            const bool single = morphcl::is_single_file(morphcl::parse_frame_format(format));
            const auto out = [&](const std::string& name) {
              return single ? dir.file(name + "." + format) : dir.file(name + ".%04d." + format);
            };
            OutputSpec serial_spec = morphcl::make_output_spec(out("serial"), format, "frame", mesh, n_frames);
            OutputSpec async_spec = morphcl::make_output_spec(out("async"), format, "frame", mesh, n_frames);
            serial_spec.normals = async_spec.normals = normals;
            FrameWriter serial(serial_spec, mesh, n_frames);
            const auto expected = write_all(serial, frames, blocks, f32, normals);
            AsyncFrameWriter async(async_spec, mesh, n_frames, queue, slot_bytes);
            const auto got = write_all(async, frames, blocks, f32, normals);
            REQUIRE(got.size() == expected.size());
            for (std::size_t k = 0; k < got.size(); ++k) {
              CHECK(fs::path(got[k]).filename().string().substr(5) ==
                    fs::path(expected[k]).filename().string().substr(6));
              CHECK(read_bytes(got[k]) == read_bytes(expected[k]));
              fs::remove(got[k]);
              fs::remove(expected[k]);
            }
            CHECK(dir.list().empty());
          }
        }
      }
    }
  }
}

TEST_CASE("async writer: an error on the writer's thread is rethrown by the next call, only whole frames stay",
          "[io][async]") {
  const unsigned seed = test_seed(9102);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const Shape mesh = random_strip(rng, 7);
  const Frames frames(rng, 12, 7);
  for (const char* pattern : {"seq.%04d.obj", "one.pc2"}) {
    INFO(pattern);
    SECTION(std::string("rethrown by finish() ") + pattern) {
      {
        AsyncFrameWriter writer(morphcl::make_output_spec(dir.file(pattern), "", "frame", mesh, 12), mesh, 12);
        writer.write(frames.block(0, 4, true, false));
        writer.write(frames.block(5, 2, true, false));  // a gap: FrameWriter rejects it on the thread
        require_error([&] { writer.finish(); }, Exit::software, {"FrameWriter", "start at frame 4"});
        // The error stays: every later call rethrows it.
        require_error([&] { writer.finish(); }, Exit::software, {"start at frame 4"});
        require_error([&] { writer.write(frames.block(4, 1, true, false)); }, Exit::software, {"start at frame 4"});
      }
      // The frames before the gap are complete files of a sequence; a single file is whole or absent.
      CHECK(dir.list() == (std::string(pattern) == "one.pc2"
                               ? std::vector<std::string>{}
                               : std::vector<std::string>{"seq.0001.obj", "seq.0002.obj", "seq.0003.obj",
                                                          "seq.0004.obj"}));
    }
    SECTION(std::string("rethrown by a later write() ") + pattern) {
      bool thrown = false;
      {
        AsyncFrameWriter writer(morphcl::make_output_spec(dir.file(pattern), "", "frame", mesh, 12), mesh, 12, 1);
        writer.write(frames.block(0, 3, true, false));
        writer.write(frames.block(3, 2, false, true));  // normals not asked for are fine; a gap next
        writer.write(frames.block(6, 2, true, false));
        // Sooner or later a write finds the error (the queue holds one block, so at most two more calls).
        try {
          for (int k = 0; k < 3; ++k) writer.write(frames.block(8, 1, true, false));
        } catch (const Error& e) {
          thrown = true;
          CHECK(e.exit_code() == static_cast<int>(Exit::software));
          CHECK(std::string(e.what()).find("start at frame 5") != std::string::npos);
        }
      }
      CHECK(thrown);
      CHECK(dir.list() == (std::string(pattern) == "one.pc2"
                               ? std::vector<std::string>{}
                               : std::vector<std::string>{"seq.0001.obj", "seq.0002.obj", "seq.0003.obj",
                                                          "seq.0004.obj", "seq.0005.obj"}));
    }
  }
}

TEST_CASE("async writer: a producer that throws leaves only complete frames, no temporary", "[io][async]") {
  const unsigned seed = test_seed(9103);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const Shape mesh = random_strip(rng, 93);
  const Frames frames(rng, 17, 93);
  for (const char* pattern : {"seq.%04d.ply", "one.npy", "one.glb"}) {
    INFO(pattern);
    for (const int queue : {1, 2}) {
      const auto produce = [&] {
        AsyncFrameWriter writer(morphcl::make_output_spec(dir.file(pattern), "", "frame", mesh, 17), mesh, 17, queue);
        for (int first = 0; first < 17; first += 3) {
          if (first == 9) throw std::runtime_error("the device failed");
          writer.write(frames.block(first, std::min(3, 17 - first), true, false));
        }
        writer.finish();
      };
      CHECK_THROWS_WITH(produce(), "the device failed");
      // A single file is whole or absent; a sequence keeps the frames the thread finished (of the first 9).
      for (const std::string& name : dir.list()) {
        INFO(name);
        CHECK(std::string(pattern).rfind("seq.", 0) == 0);
        CHECK(name.size() == std::string("seq.0001.ply").size());
        CHECK(name.rfind("seq.000", 0) == 0);
        CHECK(std::stoi(name.substr(4, 4)) <= 9);
      }
      std::error_code ec;
      for (const std::string& name : dir.list()) fs::remove(dir.file(name), ec);
    }
  }
}

TEST_CASE("async writer: an incomplete run renames the complete frames of a sequence, as FrameWriter does",
          "[io][async]") {
  const unsigned seed = test_seed(9104);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const Shape mesh = random_strip(rng, 7);
  const Frames frames(rng, 5, 7);
  {
    AsyncFrameWriter writer(morphcl::make_output_spec(dir.file("f.%04d.off"), "", "frame", mesh, 5), mesh, 5);
    writer.write(frames.block(0, 3, false, false));
    require_error([&] { writer.finish(); }, Exit::io, {"only 3 of 5 frames", "the first 3 frames were written"});
  }
  CHECK(dir.list() == std::vector<std::string>{"f.0001.off", "f.0002.off", "f.0003.off"});
  {
    AsyncFrameWriter writer(morphcl::make_output_spec(dir.file("all.npy"), "", "frame", mesh, 5), mesh, 5);
    writer.write(frames.block(0, 4, false, false));
    require_error([&] { writer.finish(); }, Exit::io, {"all.npy", "only 4 of 5", "nothing was written"});
  }
  CHECK(dir.list().size() == 3);
}

TEST_CASE("async writer: errors the producer can see come at once", "[io][async]") {
  TempDir dir;
  const unsigned seed = test_seed(9105);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_strip(rng, 7);
  require_error(
      [&] {
        AsyncFrameWriter w(morphcl::make_output_spec(dir.file("none/x.pc2"), "", "frame", mesh, 2), mesh, 2);
      },
      Exit::cant_create, {"cannot create the lock file", "none/x.pc2"});
  require_error(
      [&] {
        AsyncFrameWriter w(morphcl::make_output_spec(dir.file("x.pc2"), "", "frame", mesh, 2), mesh, 2, 0);
      },
      Exit::software, {"a queue of 0 blocks"});
  AsyncFrameWriter w(morphcl::make_output_spec(dir.file("x.pc2"), "", "frame", mesh, 2), mesh, 2);
  FrameBlock empty;
  empty.n_vertices = 7;
  require_error([&] { w.write(empty); }, Exit::software, {"exactly one of f32 and f64"});
  const Frames frames(rng, 2, 7);
  w.write(frames.block(0, 2, true, false));
  CHECK(w.finish() == std::vector<std::string>{dir.file("x.pc2")});
  require_error([&] { w.write(frames.block(0, 1, true, false)); }, Exit::software, {"after finish()"});
}

TEST_CASE("async writer: the queue holds at most queue_blocks pieces, however many frames pass", "[io][async]") {
  const unsigned seed = test_seed(9106);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const int n_vertices = 1001, block_frames = 7;
  const Shape mesh = random_strip(rng, n_vertices);
  const Frames frames(rng, block_frames, n_vertices);
  const std::size_t block_bytes = static_cast<std::size_t>(block_frames) * n_vertices * 3 * sizeof(float);
  const std::size_t frame_bytes = block_bytes / block_frames;
  // Slots that take a whole block, and slots of two frames (each block then goes in pieces of 2, 2, 2 and 1).
  for (const std::size_t slot_bytes : {std::size_t(64) << 20, 2 * frame_bytes + 5}) {
    for (const int queue : {1, 2, 3}) {
      for (const int n_blocks : {3, 60}) {
        INFO("queue " << queue << ", " << n_blocks << " blocks, slot " << slot_bytes << " bytes");
        const int n_frames = n_blocks * block_frames;
        const std::size_t piece_bytes = std::min(block_bytes, slot_bytes / frame_bytes * frame_bytes);
        AsyncFrameWriter writer(morphcl::make_output_spec(dir.file("big.pc2"), "", "frame", mesh, n_frames), mesh,
                                n_frames, queue, slot_bytes);
        std::size_t most = 0;
        for (int b = 0; b < n_blocks; ++b) {
          FrameBlock block = frames.block(0, block_frames, true, false);
          block.first_frame = b * block_frames;
          writer.write(block);
          most = std::max(most, writer.queue_bytes());
        }
        writer.finish();
        CHECK(most >= piece_bytes);
        CHECK(most <= static_cast<std::size_t>(queue) * piece_bytes);
        // The file holds every block, in order.
        const auto data = morphcl::read_pc2(dir.file("big.pc2"));
        REQUIRE(data.n_frames == n_frames);
        for (int f = 0; f < n_frames; f += 37)
          CHECK(static_cast<float>(data.positions[(static_cast<std::size_t>(f) * n_vertices + 5) * 3 + 1]) ==
                frames.f32[(static_cast<std::size_t>(f % block_frames) * n_vertices + 5) * 3 + 1]);
        fs::remove(dir.file("big.pc2"));
      }
    }
  }
}

TEST_CASE("async writer: a slot that cannot be filled gives the error back and the slot back", "[io][async]") {
  const unsigned seed = test_seed(9107);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const int n_vertices = 1001, n_frames = 14;
  const Shape mesh = random_strip(rng, n_vertices);
  const Frames frames(rng, n_frames, n_vertices);
  const std::size_t frame_bytes = static_cast<std::size_t>(n_vertices) * 3 * sizeof(float);
  // One slot: were it not handed back after the failure, the next write would wait for it for ever.
  AsyncFrameWriter writer(morphcl::make_output_spec(dir.file("f.pc2"), "", "frame", mesh, n_frames), mesh, n_frames,
                          1);
  fail_array_new_from = 7 * frame_bytes;  // the slot's buffer for 7 frames
  CHECK_THROWS_AS(writer.write(frames.block(0, 7, true, false)), std::bad_alloc);
  CHECK(fail_array_new_from == 0);  // it was the slot's allocation that failed
  fail_array_new_from = 0;
  // Nothing of that block was queued: the run goes on from frame 0 and completes. A write waiting for a slot that
  // never comes back would wait for ever, and so would the writer's destructor: the run stops here instead.
  auto next = std::async(std::launch::async, [&] {
    writer.write(frames.block(0, 7, true, false));
    writer.write(frames.block(7, 7, true, false));
  });
  if (next.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    std::fprintf(stderr, "async writer: the slot that failed to fill never came back (a write waited 60 s)\n");
    std::_Exit(1);
  }
  next.get();
  CHECK(writer.finish() == std::vector<std::string>{dir.file("f.pc2")});
  CHECK(fs::file_size(dir.file("f.pc2")) == 32 + n_frames * frame_bytes);
}
