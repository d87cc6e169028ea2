#pragma once
// Helpers shared by the benchmarks: the device they run on, and the machine's own write bandwidth to compare with.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <exception>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "runtime/cl_runtime.hpp"
#include "morphcl/runtime/device.hpp"

namespace morphcl::bench {

/// The device chosen by $MORPHCL_DEVICE (default: the first GPU, else the first CPU), opened once; empty, with
/// the reason in `why`, when there is none.
inline const std::optional<Device>& bench_device(std::string* why = nullptr) {
  static std::string reason;
  static const std::optional<Device> device = []() -> std::optional<Device> {
    try {
      return Device::open(device_spec(""));
    } catch (const std::exception& e) {
      reason = e.what();
      return std::nullopt;
    }
  }();
  if (why) *why = reason;
  return device;
}

/// Ordinary stores read each cache line before writing it (read for ownership); streaming (non-temporal)
/// stores write whole lines to memory without reading them, and on some machines are far faster.
enum class Store { cached, streaming };

/// True where this build can issue streaming stores.
constexpr bool has_streaming_stores() {
#if defined(__SSE2__)
  return true;
#else
  return false;
#endif
}

/// A 256 MiB float buffer, touched once before any timing so that no page fault is timed.
class FillBuffer {
 public:
  static constexpr std::size_t kBytes = std::size_t(256) << 20;
  static constexpr std::size_t kValues = kBytes / sizeof(float);

  static FillBuffer& instance() {
    static FillBuffer buffer;
    return buffer;
  }

  /// Writes `value` everywhere, each of `threads` threads filling its own contiguous part.
  void fill(int threads, float value, Store store) {
    const std::size_t n = static_cast<std::size_t>(threads);
    // Parts of whole 64-byte lines, so that every part of the aligned buffer starts aligned.
    const std::size_t part = (kValues / n + 15) / 16 * 16;
    std::vector<std::thread> workers;
    workers.reserve(n - 1);
    // The calling thread takes part 0, so one thread starts no thread at all.
    for (std::size_t t = 1; t < n; ++t)
      workers.emplace_back([this, t, part, value, store] {
        fill_part(std::min(kValues, t * part), std::min(kValues, (t + 1) * part), value, store);
      });
    fill_part(0, std::min(kValues, part), value, store);
    for (auto& w : workers) w.join();
    benchmark::DoNotOptimize(data_.get());
    benchmark::ClobberMemory();
  }

 private:
  struct Free {
    void operator()(float* p) const { ::operator delete[](p, std::align_val_t(64)); }
  };

  FillBuffer() : data_(static_cast<float*>(::operator new[](kBytes, std::align_val_t(64)))) {
    fill(2, 0.0f, Store::cached);
  }

  void fill_part(std::size_t begin, std::size_t end, float value, Store store) {
    float* p = data_.get();
#if defined(__SSE2__)
    if (store == Store::streaming) {
      const __m128 v = _mm_set1_ps(value);
      for (std::size_t i = begin; i < end; i += 4) _mm_stream_ps(p + i, v);
      _mm_sfence();
      return;
    }
#endif
    std::fill(p + begin, p + end, value);
  }

  std::unique_ptr<float, Free> data_;
};

/// Bytes per second of a fill: the median of `repeats` timed fills.
inline double fill_rate(int threads, Store store, int repeats) {
  auto& buffer = FillBuffer::instance();
  std::vector<double> seconds;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    buffer.fill(threads, static_cast<float>(r + 1), store);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(seconds.begin(), seconds.begin() + repeats / 2, seconds.end());
  return static_cast<double>(FillBuffer::kBytes) / seconds[static_cast<std::size_t>(repeats / 2)];
}

/// The machine's write bandwidth in bytes per second, measured once: the best of 1 and 2 threads, with
/// ordinary and (where there are any) streaming stores.
inline double fill_bandwidth() {
  static const double rate = [] {
    double best = 0;
    for (const Store store : {Store::cached, Store::streaming}) {
      if (store == Store::streaming && !has_streaming_stores()) continue;
      for (const int threads : {1, 2}) best = std::max(best, fill_rate(threads, store, 7));
    }
    return best;
  }();
  return rate;
}

/// The device's own write ceiling in bytes per second, measured once: kernels/fill_values.cl over 256 MiB of
/// floats, the median of 7 event-timed launches after one warm-up; 0 when there is no device.
inline double device_fill_bandwidth() {
  static const double rate = [] {
    const auto& device = bench_device();
    if (!device) return 0.0;
    auto& cl = device->impl();
    const int n_values = static_cast<int>(FillBuffer::kValues);
    cl::Buffer out(cl.context, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, FillBuffer::kBytes);
    cl::Kernel kernel(cl.program("fill_values.cl", Precision::f32), "fill_values");
    kernel.setArg(0, out);
    kernel.setArg(1, n_values);
    const std::size_t items = static_cast<std::size_t>(n_values / 16 + 1);
    std::vector<double> seconds;
    for (int r = 0; r < 8; ++r) {
      kernel.setArg(2, static_cast<float>(r));
      cl::Event done;
      cl.queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange((items + 63) / 64 * 64), cl::NullRange, nullptr,
                                    &done);
      done.wait();
      if (r > 0) seconds.push_back(event_seconds(done));
    }
    std::nth_element(seconds.begin(), seconds.begin() + 3, seconds.end());
    return static_cast<double>(FillBuffer::kBytes) / seconds[3];
  }();
  return rate;
}

/// The counters every frame benchmark reports, per iteration: `written` and `read` bytes, `frames` frames.
/// Rate counters divide by the benchmark's own time (the kernel event time where manual time is used); the
/// fractions divide the same rate, from the seconds the caller summed, by the host's fill bandwidth and by the
/// device's own write ceiling, and print as plain numbers.
inline void set_frame_counters(benchmark::State& state, double written, double read, int frames, double timed_seconds) {
  using benchmark::Counter;
  state.counters["bytes_written_per_second"] = Counter(written, Counter::kIsIterationInvariantRate);
  if (read > 0) state.counters["bytes_read_per_second"] = Counter(read, Counter::kIsIterationInvariantRate);
  state.counters["frames_per_second"] = Counter(frames, Counter::kIsIterationInvariantRate);
  const double fill = fill_bandwidth();
  state.counters["fill_bytes_per_second"] = Counter(fill);
  if (timed_seconds > 0) {
    const double rate = written * static_cast<double>(state.iterations()) / timed_seconds;
    state.counters["fraction_of_fill"] = Counter(rate / fill);
    const double device_fill = device_fill_bandwidth();
    if (device_fill > 0) state.counters["fraction_of_device_fill"] = Counter(rate / device_fill);
  }
}

/// main() of every benchmark binary: names the device in the context, then runs what the flags select.
inline int bench_main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::string why;
  const auto& device = bench_device(&why);
  benchmark::AddCustomContext("morphcl_device", device ? device->info().index() + " " + device->info().name
                                                       : "none (" + why + ")");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace morphcl::bench
