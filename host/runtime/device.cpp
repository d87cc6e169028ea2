// Listing and choosing OpenCL devices, and building the embedded programs on them.
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstdio>
#include <mutex>
#include <sstream>

#include <unistd.h>

#include "morphcl/runtime/pcg_device.hpp"
#include "runtime/cl_runtime.hpp"

namespace morphcl {
namespace {

const char* kNoPlatformHelp =
    "no OpenCL platform found (CL_PLATFORM_NOT_FOUND_KHR): install an OpenCL driver, e.g. on Debian or Ubuntu "
    "`apt-get install pocl-opencl-icd` for the CPU (PoCL), or your GPU vendor's OpenCL ICD; `--device reference` "
    "runs the Eigen CPU reference without OpenCL";

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string type_name(cl_device_type type) {
  if (type & CL_DEVICE_TYPE_GPU) return "gpu";
  if (type & CL_DEVICE_TYPE_CPU) return "cpu";
  if (type & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  return "other";
}

// The realv width of kernels/common.clh for a device: a CPU device's native float vector (4 floats with SSE, 8
// with AVX2, 16 with AVX-512), since a wider vector changes how x86 passes it between functions; 64 bytes
// (a cache line) on GPUs and others, which have no such limit.
int vector_bytes_of(const cl::Device& device, cl_device_type type) {
  const char* env = std::getenv("MORPHCL_VECTOR_BYTES");
  if (env && *env) {
    const std::string value = env;
    if (value != "16" && value != "32" && value != "64")
      throw Error(Exit::usage, "MORPHCL_VECTOR_BYTES=" + value + ": expected 16, 32 or 64");
    return std::stoi(value);
  }
  if (!(type & CL_DEVICE_TYPE_CPU)) return 64;
  return cpu_vector_bytes(device.getInfo<CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT>());
}

// $MORPHCL_DEVICE_KIND (cpu or gpu) in place of the device's own type, for the host's choices by kind (the
// solver's layout, where blocks stay, the kernels picked): a GPU's choices run on PoCL. The kernels' vector width
// stays the device's own.
std::string kind_by_environment(const std::string& type) {
  const char* env = std::getenv("MORPHCL_DEVICE_KIND");
  if (!env || !*env) return type;
  const std::string value = env;
  if (value != "cpu" && value != "gpu")
    throw Error(Exit::usage, "MORPHCL_DEVICE_KIND=" + value + ": expected cpu or gpu");
  return value;
}

struct Found {
  DeviceInfo info;
  cl::Device device;
};

std::vector<Found> find_devices() {
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error& e) {
    if (e.err() == -1001) throw Error(Exit::unavailable, kNoPlatformHelp);
    throw_cl_error(e, "listing OpenCL platforms");
  }
  if (platforms.empty()) throw Error(Exit::unavailable, kNoPlatformHelp);
  std::vector<Found> found;
  return with_cl_errors("listing OpenCL devices", [&] {
    for (std::size_t p = 0; p < platforms.size(); ++p) {
      std::vector<cl::Device> devices;
      try {
        platforms[p].getDevices(CL_DEVICE_TYPE_ALL, &devices);
      } catch (const cl::Error& e) {
        // A platform with no devices reports CL_DEVICE_NOT_FOUND; it simply contributes none.
        if (e.err() != CL_DEVICE_NOT_FOUND) throw;
      }
      for (std::size_t d = 0; d < devices.size(); ++d) {
        Found f;
        f.device = devices[d];
        f.info.platform = static_cast<int>(p);
        f.info.device = static_cast<int>(d);
        f.info.platform_name = platforms[p].getInfo<CL_PLATFORM_NAME>();
        f.info.name = devices[d].getInfo<CL_DEVICE_NAME>();
        f.info.type = kind_by_environment(type_name(devices[d].getInfo<CL_DEVICE_TYPE>()));
        f.info.compute_units = devices[d].getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
        f.info.global_mem_bytes = devices[d].getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
        f.info.max_alloc_bytes = devices[d].getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
        f.info.fp64 = devices[d].getInfo<CL_DEVICE_DOUBLE_FP_CONFIG>() != 0;
        f.info.vector_bytes = vector_bytes_of(devices[d], devices[d].getInfo<CL_DEVICE_TYPE>());
        // A bad $MORPHCL_PCG_LAYOUT is refused as the devices are found, as a bad vector width is: before any
        // output is opened.
        OpenclPcgBackend::layout_named_by_environment();
        // Names come padded or NUL-terminated from some drivers.
        f.info.name.erase(std::find(f.info.name.begin(), f.info.name.end(), '\0'), f.info.name.end());
        f.info.platform_name.erase(std::find(f.info.platform_name.begin(), f.info.platform_name.end(), '\0'),
                                   f.info.platform_name.end());
        found.push_back(f);
      }
    }
    if (found.empty()) throw Error(Exit::unavailable, "OpenCL platforms exist but none has a device");
    return found;
  });
}

std::string describe(const std::vector<Found>& found) {
  std::ostringstream out;
  for (const auto& f : found) out << "\n  " << f.info.index() << "  " << f.info.type << "  " << f.info.name;
  return out.str();
}

bool parse_index(const std::string& spec, int& platform, int& device) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size()) return false;
  const auto digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  };
  const std::string p = spec.substr(0, colon), d = spec.substr(colon + 1);
  if (!digits(p) || !digits(d) || p.size() > 6 || d.size() > 6) return false;
  platform = std::stoi(p);
  device = std::stoi(d);
  return true;
}

// What the process writes to stderr while it lives: some OpenCL compilers (PoCL's clang) print their diagnostics
// there themselves ("3 warnings generated."), which belong in the build log of a failed build, not on the user's
// terminal after a good one. Builds are serialised so that two captures never nest.
class StderrCapture {
 public:
  StderrCapture() : lock_(mutex()) {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (file_) saved_ = dup(STDERR_FILENO);
    if (saved_ >= 0 && dup2(fileno(file_), STDERR_FILENO) < 0) {
      close(saved_);
      saved_ = -1;
    }
  }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  ~StderrCapture() {
    restore();
    if (file_) std::fclose(file_);
  }
  /// Puts stderr back and returns what was written to it meanwhile.
  std::string finish() {
    restore();
    std::string text;
    if (!file_) return text;
    std::rewind(file_);
    char buffer[4096];
    std::size_t got = 0;
    while ((got = std::fread(buffer, 1, sizeof buffer, file_)) > 0 && text.size() < (1u << 20)) text.append(buffer, got);
    return text;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    dup2(saved_, STDERR_FILENO);
    close(saved_);
    saved_ = -1;
  }
  std::lock_guard<std::mutex> lock_;
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

}  // namespace

int cpu_vector_bytes(unsigned native_float_width) {
  int bytes = 16;
  while (bytes < 64 && static_cast<unsigned>(bytes) < 4 * native_float_width) bytes *= 2;
  return bytes;
}

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> infos;
  for (const auto& f : find_devices()) infos.push_back(f.info);
  return infos;
}

std::string device_spec(const std::string& requested) {
  if (!requested.empty()) return requested;
  const char* env = std::getenv("MORPHCL_DEVICE");
  return env ? std::string(env) : std::string();
}

bool is_reference(const std::string& spec) { return lower(spec) == "reference"; }

Device Device::open(const std::string& spec) {
  if (is_reference(spec)) throw Error(Exit::usage, "the reference backend has no OpenCL device");
  const auto found = find_devices();
  const Found* chosen = nullptr;
  int platform = 0, device = 0;
  const std::string want = lower(spec);
  if (want.empty()) {
    for (const auto& f : found)
      if (!chosen && f.info.type == "gpu") chosen = &f;
    for (const auto& f : found)
      if (!chosen && f.info.type == "cpu") chosen = &f;
    if (!chosen) chosen = &found.front();
  } else if (parse_index(want, platform, device)) {
    for (const auto& f : found)
      if (f.info.platform == platform && f.info.device == device) chosen = &f;
  } else if (want == "cpu" || want == "gpu") {
    for (const auto& f : found)
      if (!chosen && f.info.type == want) chosen = &f;
  } else {
    for (const auto& f : found)
      if (!chosen && lower(f.info.name).find(want) != std::string::npos) chosen = &f;
  }
  if (!chosen)
    throw Error(Exit::unavailable, "no OpenCL device matches '" + spec + "' (expected P:D, cpu, gpu, reference or "
                                   "part of a device name); the devices are:" + describe(found));
  Device result;
  result.impl_ = std::make_shared<Impl>();
  Impl& impl = *result.impl_;
  impl.info = chosen->info;
  impl.device = chosen->device;
  with_cl_errors("opening " + impl.info.name, [&] {
    impl.context = cl::Context(impl.device);
    impl.queue = cl::CommandQueue(impl.context, impl.device, CL_QUEUE_PROFILING_ENABLE);
  });
  impl.buffers = BufferPool::make(impl.context, static_cast<std::size_t>(impl.info.global_mem_bytes / 4));
  return result;
}

std::shared_ptr<PooledBuffer> BufferPool::take(std::size_t bytes) {
  bytes = std::max<std::size_t>(1, bytes);
  auto b = std::make_unique<PooledBuffer>();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto fit = free_.lower_bound(bytes);
    if (fit != free_.end()) {
      b->bytes = fit->first;
      b->buffer = std::move(fit->second.buffer);
      free_bytes_ -= fit->first;
      free_.erase(fit);
    }
  }
  if (b->bytes == 0) {
    b->buffer = cl::Buffer(context_, CL_MEM_READ_WRITE, bytes);
    b->bytes = bytes;
  }
  // The last handle hands the buffer back while the pool lives.
  return std::shared_ptr<PooledBuffer>(b.release(), [pool = self_](PooledBuffer* buffer) {
    if (const auto p = pool.lock()) p->give_back(buffer->bytes, std::move(buffer->buffer));
    delete buffer;
  });
}

void BufferPool::give_back(std::size_t bytes, cl::Buffer&& buffer) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (bytes > limit_) return;  // released
  // The longest unused go first until this one fits.
  while (free_bytes_ + bytes > limit_ && !free_.empty()) {
    auto oldest = free_.begin();
    for (auto it = free_.begin(); it != free_.end(); ++it)
      if (it->second.returned < oldest->second.returned) oldest = it;
    free_bytes_ -= oldest->first;
    free_.erase(oldest);
  }
  free_.emplace(bytes, Free{std::move(buffer), ++returns_});
  free_bytes_ += bytes;
}

std::size_t BufferPool::free_bytes() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return free_bytes_;
}

void BufferPool::release() {
  const std::lock_guard<std::mutex> lock(mutex_);
  free_.clear();
  free_bytes_ = 0;
}

std::shared_ptr<PooledBuffer> Device::Impl::take_buffer(std::size_t bytes) {
  // The message is made only for a failure: this runs for every block a solve makes.
  try {
    return buffers->take(bytes);
  } catch (const cl::Error& e) {
    throw_cl_error(e, "allocating a buffer of " + std::to_string(bytes) + " bytes on " + info.name);
  }
}

std::size_t Device::kept_bytes() const { return impl_ ? impl_->buffers->free_bytes() : 0; }

void Device::release_kept_buffers() const {
  if (impl_) impl_->buffers->release();
}

const DeviceInfo& Device::info() const { return impl_->info; }

void Device::require(Precision precision) const {
  if (precision == Precision::f64 && !info().fp64)
    throw Error(Exit::unavailable, "--precision double: device " + info().index() + " '" + info().name +
                                       "' has no fp64 support; use --precision float or another device");
}

cl::Program& Device::Impl::program(const std::string& file, Precision precision, const std::string& extra_options,
                                   int vector_bytes) {
  const std::string options = std::string("-cl-std=CL1.2") + (precision == Precision::f64 ? " -DMORPHCL_DOUBLE" : "") +
                              " -DMORPHCL_VECTOR_BYTES=" + std::to_string(vector_bytes > 0 ? vector_bytes : info.vector_bytes) +
                              (extra_options.empty() ? "" : " " + extra_options);
  const std::string key = file + "|" + options;
  auto cached = programs.find(key);
  if (cached != programs.end()) return cached->second;

  const auto& sources = kernel_sources();
  const auto find = [&](const std::string& name) -> const std::string& {
    for (const auto& s : sources)
      if (s.first == name) return s.second;
    throw Error(Exit::software, "no embedded kernel file named " + name);
  };
  // common.clh goes first in every program; the kernel file then skips its own #include of it.
  cl::Program::Sources program_sources{find("common.clh"), find(file)};
  return programs.emplace(key, build_program(*this, "kernels/" + file, program_sources, options)).first->second;
}

cl::Program build_program(const Device::Impl& impl, const std::string& name, const cl::Program::Sources& sources,
                          const std::string& options) {
  cl::Program program = with_cl_errors("creating program " + name, [&] { return cl::Program(impl.context, sources); });
  StderrCapture printed;
  try {
    program.build(std::vector<cl::Device>{impl.device}, options.c_str());
  } catch (const cl::Error& e) {
    const std::string compiler_output = printed.finish();
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(impl.device);
    } catch (const cl::Error&) {
      log = "(the build log could not be read)";
    }
    if (!compiler_output.empty() && log.find(compiler_output) == std::string::npos) log += "\n" + compiler_output;
    throw Error(Exit::software, "building " + name + " (options: " + options + ") on device '" + impl.info.name +
                                    "' failed: " + cl_error_name(e.err()) + "\nbuild log:\n" + log);
  }
  return program;
}

void build_programs(const Device& device, Precision precision, const std::vector<std::string>& files) {
  device.require(precision);
  for (const std::string& file : files) device.impl().program(file, precision);
}

void build_all_programs(const Device& device, Precision precision, const std::string& extra_options,
                        int vector_bytes) {
  device.require(precision);
  for (const auto& source : kernel_sources()) {
    const std::string& name = source.first;
    if (name.size() > 3 && name.compare(name.size() - 3, 3, ".cl") == 0)
      device.impl().program(name, precision, extra_options, vector_bytes);
  }
}

}  // namespace morphcl
