cmake_minimum_required(VERSION 3.16)
project(morphcl VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the frame generator is useless slow, and the benchmarks need it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(MORPHCL_BUILD_TESTS "Build the Catch2 tests" ON)
option(MORPHCL_BUILD_BENCH "Build the Google Benchmark benchmarks" ON)
option(MORPHCL_OPENCL_TESTS "Build the tests that need an OpenCL device (off in the sanitizer build)" ON)
option(MORPHCL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# MPI for the command line (mpirun -n R morphcl METHOD ...): AUTO builds it when MPI is found, ON requires it, OFF
# leaves it out. The library never uses MPI.
set(MORPHCL_MPI AUTO CACHE STRING "Build the command line with MPI: AUTO, ON or OFF")
set_property(CACHE MORPHCL_MPI PROPERTY STRINGS AUTO ON OFF)
# The Python module (python/): AUTO builds it when python3-dev and pybind11-dev are found, ON requires them, OFF
# leaves it out (the sanitizer and fuzz builds).
set(MORPHCL_PYTHON AUTO CACHE STRING "Build the Python module: AUTO, ON or OFF")
set_property(CACHE MORPHCL_PYTHON PROPERTY STRINGS AUTO ON OFF)
option(MORPHCL_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; scripts/fuzz.sh builds them in build-fuzz/)" OFF)

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCL REQUIRED)
# tinyobjloader: the OBJ reader's oracle in the tests and the fuzz targets (tests/tinyobj_oracle.cpp); the library
# reads OBJ with its own pass and needs it not.
if(MORPHCL_BUILD_TESTS OR MORPHCL_FUZZ)
  find_package(tinyobjloader REQUIRED)
endif()
find_package(CLI11 REQUIRED)
# GLB frames: tinygltf is used header-only (its implementation is compiled into the library, glb.cpp), with
# nlohmann json; neither is needed by a program that links the installed library.
find_path(MORPHCL_TINYGLTF_INCLUDE tiny_gltf.h)
find_path(MORPHCL_NLOHMANN_JSON_INCLUDE nlohmann/json.hpp)
if(NOT MORPHCL_TINYGLTF_INCLUDE OR NOT MORPHCL_NLOHMANN_JSON_INCLUDE)
  message(FATAL_ERROR "tiny_gltf.h and nlohmann/json.hpp are needed: install libtinygltf-dev and nlohmann-json3-dev")
endif()

if(MORPHCL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # The solvers at -O1 in a sanitized Debug build (tests/CMakeLists.txt does the same for their tests): at -O0
  # their Eigen loops made single tests take minutes.
  set_source_files_properties(solvers/amg.cpp solvers/projection.cpp PROPERTIES COMPILE_OPTIONS -O1)
endif()

set(MORPHCL_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# Kernels are pure OpenCL C files, embedded at build time with #line so build logs name the real files.
set(MORPHCL_KERNELS
  kernels/common.clh
  kernels/affine_frames.cl
  kernels/arap.cl
  kernels/blend.cl
  kernels/differential.cl
  kernels/pcg.cl
  kernels/fill_values.cl
  kernels/intrinsic.cl
  kernels/normals.cl
)
set(MORPHCL_KERNEL_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/kernel_sources.cpp)
string(REPLACE ";" "|" MORPHCL_KERNEL_LIST "${MORPHCL_KERNELS}")
add_custom_command(
  OUTPUT ${MORPHCL_KERNEL_CPP}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DOUTPUT=${MORPHCL_KERNEL_CPP}
          "-DKERNELS=${MORPHCL_KERNEL_LIST}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${MORPHCL_KERNELS} cmake/embed_kernels.cmake
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)

add_library(morphcl STATIC
  # The vocabulary every layer shares (morphcl/*.hpp): shapes, frames, errors, comparisons.
  host/core/check.cpp
  host/core/frames.cpp
  host/core/tet.cpp
  # The OpenCL runtime (morphcl/runtime/): devices, programs, frame buffers, the batched PCG's device backend.
  host/runtime/backend.cpp
  host/runtime/cl_errors.cpp
  host/runtime/device.cpp
  host/runtime/device_frames.cpp
  host/runtime/pcg_device.cpp
  # The methods (morphcl/methods/): each a plan, a device path and an Eigen reference.
  host/methods/affine_frames.cpp
  host/methods/affine_math.cpp
  host/methods/arap_device.cpp
  host/methods/arap_plan.cpp
  host/methods/blend.cpp
  host/methods/differential_device.cpp
  host/methods/differential_plan.cpp
  host/methods/differential_separable.cpp
  host/methods/frame_solve.cpp
  host/methods/info.cpp
  host/methods/intrinsic.cpp
  host/methods/intrinsic_plan.cpp
  host/methods/normals.cpp
  # Shapes in, frames out (morphcl/io/): one file per format with its shape reader, frame writer and frame reader;
  # what the formats share; FrameWriter, which dispatches to them; previews, the built-in shapes.
  host/io/glb.cpp
  host/io/mdd.cpp
  host/io/medit.cpp
  host/io/msh.cpp
  host/io/npy.cpp
  host/io/obj.cpp
  host/io/off.cpp
  host/io/pc2.cpp
  host/io/ply.cpp
  host/io/polygon.cpp
  host/io/svg.cpp
  host/io/tetgen.cpp
  host/io/usda.cpp
  host/io/vtu.cpp
  host/io/async_writer.cpp
  host/io/builtin_shapes.cpp
  host/io/frame_writer.cpp
  host/io/inputs.cpp
  host/io/output.cpp
  host/io/output_file.cpp
  host/io/parse.cpp
  host/io/point_cache.cpp
  host/io/preview.cpp
  host/io/shard.cpp
  # The solvers (morphcl/solvers/): backend-generic batched PCG, multigrid, projection.
  solvers/amg.cpp
  solvers/projection.cpp
  ${MORPHCL_KERNEL_CPP}
)
add_library(morphcl::morphcl ALIAS morphcl)
target_include_directories(morphcl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/host>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/solvers>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(morphcl PRIVATE ${MORPHCL_WARNINGS})
target_include_directories(morphcl SYSTEM PRIVATE ${MORPHCL_TINYGLTF_INCLUDE} ${MORPHCL_NLOHMANN_JSON_INCLUDE})
target_link_libraries(morphcl PUBLIC Eigen3::Eigen PRIVATE OpenCL::OpenCL)

# cairo draws the figures; only the command line needs it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# The command line (host/cli/): uses every layer of the library; nothing in the library uses it. Its parts other
# than main() form a library of their own, so that tests can reach them.
add_library(morphcl_cli_parts STATIC
  host/cli/frame_command.cpp
  host/cli/linear_command.cpp
  host/cli/affine_command.cpp
  host/cli/intrinsic_command.cpp
  host/cli/differential_command.cpp
  host/cli/arap_command.cpp
  host/cli/merge_command.cpp
  host/cli/demo.cpp
  host/cli/figure.cpp
  host/cli/info_cli.cpp
  host/cli/preview_cli.cpp
  host/cli/progress.cpp
  host/cli/ranks.cpp)
target_compile_options(morphcl_cli_parts PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_cli_parts PUBLIC morphcl CLI11::CLI11 PRIVATE PkgConfig::CAIRO)
set(MORPHCL_WITH_MPI OFF)
if(NOT MORPHCL_MPI STREQUAL "OFF")
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API from C++; not the deprecated C++ bindings
  if(MORPHCL_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI QUIET COMPONENTS CXX)
  endif()
  if(MPI_CXX_FOUND)
    set(MORPHCL_WITH_MPI ON)
    target_compile_definitions(morphcl_cli_parts PRIVATE MORPHCL_WITH_MPI)
    target_link_libraries(morphcl_cli_parts PRIVATE MPI::MPI_CXX)
  endif()
endif()
message(STATUS "morphcl: command line with MPI: ${MORPHCL_WITH_MPI}")
add_executable(morphcl_cli host/cli/main.cpp)
set_target_properties(morphcl_cli PROPERTIES OUTPUT_NAME morphcl)
target_compile_options(morphcl_cli PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_cli PRIVATE morphcl_cli_parts CLI11::CLI11)

# Installation with a package config: find_package(morphcl) gives morphcl::morphcl.
install(TARGETS morphcl EXPORT morphclTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS morphcl_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY host/morphcl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY solvers/morphcl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT morphclTargets NAMESPACE morphcl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/morphcl)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/morphclConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/morphclConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/morphcl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/morphclConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/morphclConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/morphclConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/morphcl)

set(MORPHCL_WITH_PYTHON OFF)
if(NOT MORPHCL_PYTHON STREQUAL "OFF")
  add_subdirectory(python)
endif()

if(MORPHCL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MORPHCL_BUILD_BENCH AND NOT MORPHCL_SANITIZE)
  add_subdirectory(bench)
endif()
if(MORPHCL_FUZZ)
  add_subdirectory(fuzz)
endif()
