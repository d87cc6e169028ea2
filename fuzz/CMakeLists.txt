# libFuzzer targets, one per reader: fuzz_<name> runs read_fuzzer.cpp with MORPHCL_FUZZ_TARGET=<name>, seeded
# from corpus/<name>/ (with dict/<name>.dict where there is one). scripts/fuzz.sh builds them in a folder of their
# own with clang. The readers' sources are compiled here again, into morphcl_fuzz_readers, with the sanitizers
# (AddressSanitizer, UBSan) and libFuzzer's coverage instrumentation; so are tinyobjloader's implementation and the
# tests' oracle on it (tests/tinyobj_oracle.cpp), which the obj target holds read_obj to. The library target itself
# is left as it is (and need not be built).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MORPHCL_FUZZ needs clang for libFuzzer, but the C++ compiler is ${CMAKE_CXX_COMPILER_ID} "
                      "(${CMAKE_CXX_COMPILER}): configure a separate build folder with CXX=clang++-14, or run "
                      "scripts/fuzz.sh")
endif()

set(MORPHCL_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

# Each format's file holds its frame writer beside its readers: output_file.cpp, which those writers write through,
# comes along, and the shard reader's file brings FrameWriter (frame_writer.cpp, output.cpp) for its merge, which
# asks the vocabulary's tet.cpp for a tetrahedral mesh's boundary.
add_library(morphcl_fuzz_readers STATIC
  ${PROJECT_SOURCE_DIR}/host/io/glb.cpp
  ${PROJECT_SOURCE_DIR}/host/io/mdd.cpp
  ${PROJECT_SOURCE_DIR}/host/io/medit.cpp
  ${PROJECT_SOURCE_DIR}/host/io/msh.cpp
  ${PROJECT_SOURCE_DIR}/host/io/npy.cpp
  ${PROJECT_SOURCE_DIR}/host/io/obj.cpp
  ${PROJECT_SOURCE_DIR}/host/io/off.cpp
  ${PROJECT_SOURCE_DIR}/host/io/pc2.cpp
  ${PROJECT_SOURCE_DIR}/host/io/ply.cpp
  ${PROJECT_SOURCE_DIR}/host/io/polygon.cpp
  ${PROJECT_SOURCE_DIR}/host/io/tetgen.cpp
  ${PROJECT_SOURCE_DIR}/host/io/usda.cpp
  ${PROJECT_SOURCE_DIR}/host/io/vtu.cpp
  ${PROJECT_SOURCE_DIR}/host/io/inputs.cpp
  ${PROJECT_SOURCE_DIR}/host/io/output_file.cpp
  ${PROJECT_SOURCE_DIR}/host/io/parse.cpp
  ${PROJECT_SOURCE_DIR}/host/io/point_cache.cpp
  ${PROJECT_SOURCE_DIR}/host/io/shard.cpp
  ${PROJECT_SOURCE_DIR}/host/io/frame_writer.cpp
  ${PROJECT_SOURCE_DIR}/host/io/output.cpp
  ${PROJECT_SOURCE_DIR}/host/io/svg.cpp
  ${PROJECT_SOURCE_DIR}/host/core/tet.cpp
  ${PROJECT_SOURCE_DIR}/tests/tinyobj_oracle.cpp
  tinyobj_impl.cpp)
target_include_directories(morphcl_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(morphcl_fuzz_readers SYSTEM PRIVATE
  ${MORPHCL_TINYGLTF_INCLUDE} ${MORPHCL_NLOHMANN_JSON_INCLUDE}
  $<TARGET_PROPERTY:tinyobjloader::tinyobjloader_double,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(morphcl_fuzz_readers PRIVATE TINYOBJLOADER_USE_DOUBLE)
target_compile_options(morphcl_fuzz_readers PRIVATE -fsanitize=fuzzer-no-link ${MORPHCL_FUZZ_SANITIZERS})
target_link_libraries(morphcl_fuzz_readers PUBLIC Eigen3::Eigen)

# The driver is compiled once; target_name.cpp tells each executable which reader it runs.
add_library(morphcl_fuzz_driver OBJECT read_fuzzer.cpp)
target_compile_options(morphcl_fuzz_driver PRIVATE -fsanitize=fuzzer-no-link ${MORPHCL_FUZZ_SANITIZERS}
                                                   ${MORPHCL_WARNINGS})
target_link_libraries(morphcl_fuzz_driver PRIVATE morphcl_fuzz_readers)

set(MORPHCL_FUZZ_TARGETS obj off ply_ascii ply_binary polygon mask onset anchors weights pc2 mdd npy usda glb
    shard msh medit vtu tetgen)
add_custom_target(morphcl_fuzz)
foreach(name IN LISTS MORPHCL_FUZZ_TARGETS)
  add_executable(fuzz_${name} target_name.cpp $<TARGET_OBJECTS:morphcl_fuzz_driver>)
  target_compile_definitions(fuzz_${name} PRIVATE MORPHCL_FUZZ_TARGET=${name})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE morphcl_fuzz_readers)
  add_dependencies(morphcl_fuzz fuzz_${name})
endforeach()
