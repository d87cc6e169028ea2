// AsyncFrameWriter: a FrameWriter on its own thread behind a bounded queue of block copies.
#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "morphcl/io/io.hpp"

namespace morphcl {

namespace {

/// Values that are written once before they are read: allocated without being zeroed (a pass over memory less),
/// grown to the largest block seen and kept for the next.
template <typename T>
struct Values {
  std::unique_ptr<T[]> data;
  std::size_t capacity = 0;

  const T* copy(const T* from, std::size_t n) {
    if (!from) return nullptr;
    if (n > capacity) {
      data.reset();
      data.reset(new T[n]);
      capacity = n;
    }
    if (n) std::memcpy(data.get(), from, n * sizeof(T));
    return data.get();
  }
};

/// A copy of one block: the values live in the slot's own buffers.
struct Slot {
  FrameBlock block;
  Values<float> f32, normals_f32;
  Values<double> f64, normals_f64;

  /// Frames [first, first + count) of b, as a block of their own.
  void assign(const FrameBlock& b, int first, int count) {
    block = b;
    block.first_frame = b.first_frame + first;
    block.n_frames = count;
    const std::size_t per_frame = b.values_per_frame(), normals_per_frame = static_cast<std::size_t>(b.n_vertices) * 3;
    const std::size_t at = static_cast<std::size_t>(first) * per_frame, normals_at = first * normals_per_frame;
    const std::size_t values = static_cast<std::size_t>(count) * per_frame, normal_values = count * normals_per_frame;
    block.f32 = f32.copy(b.f32 ? b.f32 + at : nullptr, values);
    block.f64 = f64.copy(b.f64 ? b.f64 + at : nullptr, values);
    block.normals_f32 = normals_f32.copy(b.normals_f32 ? b.normals_f32 + normals_at : nullptr, normal_values);
    block.normals_f64 = normals_f64.copy(b.normals_f64 ? b.normals_f64 + normals_at : nullptr, normal_values);
  }

  std::size_t bytes() const {
    return (f32.capacity + normals_f32.capacity) * sizeof(float) +
           (f64.capacity + normals_f64.capacity) * sizeof(double);
  }
};

}  // namespace

struct AsyncFrameWriter::State {
  FrameWriter writer;
  std::vector<Slot> slots;
  std::deque<std::size_t> free, full;  ///< slot indices; `full` in block order
  mutable std::mutex mutex;
  std::condition_variable changed;
  std::exception_ptr error;  ///< the thread's first error
  bool closing = false;      ///< finish(): write what is queued, then stop
  bool abandon = false;      ///< destruction: drop what is queued and stop
  bool finished = false;
  std::thread thread;

  std::size_t slot_bytes;

  State(OutputSpec spec, const Shape& topology, int n_frames, int queue_blocks, std::size_t slot_bytes_)
      : writer(std::move(spec), topology, n_frames),
        slots(static_cast<std::size_t>(queue_blocks)),
        slot_bytes(slot_bytes_) {
    for (std::size_t k = 0; k < slots.size(); ++k) free.push_back(k);
  }

  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return abandon || closing || !full.empty(); });
      if (abandon || full.empty()) return;
      const std::size_t k = full.front();
      full.pop_front();
      lock.unlock();
      std::exception_ptr failed;
      try {
        writer.write(slots[k].block);
      } catch (...) {
        failed = std::current_exception();
      }
      lock.lock();
      free.push_back(k);
      if (failed) {
        // Nothing after a failed block is written: its successors go back to the free list.
        error = failed;
        while (!full.empty()) {
          free.push_back(full.front());
          full.pop_front();
        }
        changed.notify_all();
        return;
      }
      changed.notify_all();
    }
  }

  void stop(bool drop) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      (drop ? abandon : closing) = true;
    }
    changed.notify_all();
    if (thread.joinable()) thread.join();
  }
};

AsyncFrameWriter::AsyncFrameWriter(OutputSpec spec, const Shape& topology, int n_frames, int queue_blocks,
                                   std::size_t slot_bytes) {
  if (queue_blocks < 1)
    throw Error(Exit::software, "AsyncFrameWriter: a queue of " + std::to_string(queue_blocks) + " blocks");
  state_ = std::make_unique<State>(std::move(spec), topology, n_frames, queue_blocks, slot_bytes);
  State* s = state_.get();
  s->thread = std::thread([s] { s->run(); });
}

AsyncFrameWriter::~AsyncFrameWriter() {
  if (state_) state_->stop(true);
}

void AsyncFrameWriter::write(const FrameBlock& block) {
  State& s = *state_;
  // What the copy itself relies on; FrameWriter checks the rest on the thread.
  if ((block.f32 == nullptr) == (block.f64 == nullptr))
    throw Error(Exit::software, "FrameWriter: a block needs exactly one of f32 and f64");
  if (block.n_frames < 0 || block.n_vertices < 0 || block.dim < 1)
    throw Error(Exit::software, "FrameWriter: a block of " + std::to_string(block.n_frames) + " frames of " +
                                    std::to_string(block.n_vertices) + " vertices in " + std::to_string(block.dim) +
                                    "-D");
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.error) std::rethrow_exception(s.error);
    if (s.finished) throw Error(Exit::software, "FrameWriter: write() after finish()");
  }
  // Pieces of whole frames of at most slot_bytes (one frame at least); an empty block passes as it is.
  const std::size_t real = block.f32 ? sizeof(float) : sizeof(double);
  const std::size_t frame_bytes =
      (block.values_per_frame() + (block.has_normals() ? static_cast<std::size_t>(block.n_vertices) * 3 : 0)) * real;
  const std::size_t most = static_cast<std::size_t>(std::max(1, block.n_frames));
  const int piece =
      static_cast<int>(frame_bytes == 0 ? most : std::clamp<std::size_t>(s.slot_bytes / frame_bytes, 1, most));
  int first = 0;
  do {
    const int count = std::min(piece, block.n_frames - first);
    std::size_t k = 0;
    {
      std::unique_lock<std::mutex> lock(s.mutex);
      s.changed.wait(lock, [&] { return s.error || !s.free.empty(); });
      if (s.error) std::rethrow_exception(s.error);
      k = s.free.front();
      s.free.pop_front();
    }
    // The slot is the producer's alone until it is queued.
    try {
      s.slots[k].assign(block, first, count);
    } catch (...) {
      std::lock_guard<std::mutex> lock(s.mutex);
      s.free.push_front(k);
      throw;
    }
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      s.full.push_back(k);
    }
    s.changed.notify_all();
    first += count;
  } while (first < block.n_frames);
}

std::vector<std::string> AsyncFrameWriter::finish() {
  State& s = *state_;
  if (!s.finished) {
    s.stop(false);
    s.finished = true;
  }
  if (s.error) std::rethrow_exception(s.error);
  return s.writer.finish();
}

std::size_t AsyncFrameWriter::queue_bytes() const {
  // Only the producer resizes slots, so their capacities are its to read.
  std::size_t total = 0;
  for (const Slot& slot : state_->slots) total += slot.bytes();
  return total;
}

}  // namespace morphcl
