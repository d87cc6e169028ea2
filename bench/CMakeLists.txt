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

# Differential frames: the batched PCG on the device against the Eigen PCG and the factor-once LDLT.
add_executable(morphcl_bench_differential bench_differential.cpp)
target_compile_options(morphcl_bench_differential PRIVATE ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_bench_differential PRIVATE morphcl benchmark::benchmark Threads::Threads)
