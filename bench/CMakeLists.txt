find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

# Throughput of the blend kernel against the Eigen reference and the machine's fill bandwidth.
add_executable(morphcl_bench_blend bench_blend.cpp)
target_compile_options(morphcl_bench_blend PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_blend PRIVATE morphcl benchmark::benchmark Threads::Threads)

# Throughput of the affine kernel against the Eigen reference and the fill bandwidth, and the plan's host cost.
add_executable(morphcl_bench_affine bench_affine.cpp)
target_compile_options(morphcl_bench_affine PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_affine PRIVATE morphcl benchmark::benchmark Threads::Threads)

# Throughput of the whole intrinsic() call on the device against the double reference, and the plan's host cost.
add_executable(morphcl_bench_intrinsic bench_intrinsic.cpp)
target_compile_options(morphcl_bench_intrinsic PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_intrinsic PRIVATE morphcl benchmark::benchmark Threads::Threads)

# Differential frames: the batched PCG on the device against CHOLMOD (with OpenBLAS), Eigen's LDLT and CG, and
# ViennaCL's CG on the same OpenCL device.
find_path(MORPHCL_CHOLMOD_INCLUDE cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(MORPHCL_CHOLMOD cholmod REQUIRED)
find_path(MORPHCL_VIENNACL_INCLUDE viennacl/linalg/cg.hpp REQUIRED)
# ViennaCL's headers are not warning-clean: its one file builds without the project's warnings.
add_library(morphcl_viennacl_peer OBJECT viennacl_peer.cpp)
target_include_directories(morphcl_viennacl_peer SYSTEM PRIVATE ${MORPHCL_VIENNACL_INCLUDE})
target_compile_definitions(morphcl_viennacl_peer PRIVATE CL_TARGET_OPENCL_VERSION=120)
target_compile_options(morphcl_viennacl_peer PRIVATE -w)
target_link_libraries(morphcl_viennacl_peer PRIVATE Eigen3::Eigen OpenCL::OpenCL)
add_executable(morphcl_bench_differential bench_differential.cpp)
target_compile_options(morphcl_bench_differential PRIVATE ${MORPHCL_WARNINGS})
target_include_directories(morphcl_bench_differential SYSTEM PRIVATE ${MORPHCL_CHOLMOD_INCLUDE})
target_link_libraries(morphcl_bench_differential PRIVATE morphcl morphcl_viennacl_peer benchmark::benchmark
                                                        Threads::Threads ${MORPHCL_CHOLMOD} OpenCL::OpenCL)

# FrameWriter's bytes/s per output format to a tmpfs and to the disk, against a plain fwrite of the same bytes.
add_executable(morphcl_bench_write bench_write.cpp)
target_compile_options(morphcl_bench_write PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_write PRIVATE morphcl benchmark::benchmark)

# Frames to disk end to end (blend, affine -> PC2, NPY, PLY), serial and with the writer on its own thread, against
# the kernel alone and a plain fwrite of the same bytes.
add_executable(morphcl_bench_stream bench_stream.cpp)
target_compile_options(morphcl_bench_stream PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_stream PRIVATE morphcl benchmark::benchmark Threads::Threads)

# As-rigid-as-possible frames: the device (right-hand-side kernel + batched PCG) against the factor-once LDLT
# reference and per-frame refactoring.
add_executable(morphcl_bench_arap bench_arap.cpp)
target_compile_options(morphcl_bench_arap PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_arap PRIVATE morphcl benchmark::benchmark Threads::Threads)

# Per-frame vertex normals: a work-item per (frame, vertex) against a vector of frames per work-item, and the
# Eigen reference.
add_executable(morphcl_bench_normals bench_normals.cpp)
target_compile_options(morphcl_bench_normals PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_normals PRIVATE morphcl benchmark::benchmark Threads::Threads)
