find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch's main is compiled once and shared: catch.hpp is the heaviest header in the build.
add_library(morphcl_catch_main OBJECT catch_main.cpp)
target_link_libraries(morphcl_catch_main PUBLIC Catch2::Catch2)

# Tests that need no OpenCL device: I/O, the Eigen reference, error handling. These also run sanitized.
add_executable(morphcl_tests_host
  test_affine_math.cpp
  test_arap_reference.cpp
  test_io.cpp
  test_io_anim.cpp
  test_io_async.cpp
  test_blend_reference.cpp
  test_differential_reference.cpp
  test_intrinsic_reference.cpp
  test_batched_pcg.cpp
  test_info.cpp
  test_preview.cpp
  test_progress.cpp
)
target_compile_options(morphcl_tests_host PRIVATE ${MORPHCL_WARNINGS})
target_compile_definitions(morphcl_tests_host PRIVATE MORPHCL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_link_libraries(morphcl_tests_host PRIVATE morphcl morphcl_catch_main)
# Debian's python3-numpy lives in the system interpreter, which another python3 on the PATH may shadow.
find_program(MORPHCL_NUMPY_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
catch_discover_tests(morphcl_tests_host PROPERTIES LABELS host ENVIRONMENT "MORPHCL_PYTHON=${MORPHCL_NUMPY_PYTHON}")

if(MORPHCL_OPENCL_TESTS)
  add_executable(morphcl_tests_cl
    test_affine_frames.cpp
    test_arap_device.cpp
    test_blend.cpp
    test_device.cpp
    test_differential_device.cpp
    test_intrinsic.cpp
    test_kernels_build.cpp
    test_normals.cpp
    test_pcg_device.cpp
  )
  target_compile_options(morphcl_tests_cl PRIVATE ${MORPHCL_WARNINGS})
  target_link_libraries(morphcl_tests_cl PRIVATE morphcl morphcl_catch_main)
  catch_discover_tests(morphcl_tests_cl PROPERTIES LABELS opencl)

  # The command line end to end: exit codes, messages, files.
  add_executable(morphcl_tests_cli test_cli.cpp test_cli_stream.cpp)
  target_compile_options(morphcl_tests_cli PRIVATE ${MORPHCL_WARNINGS})
  target_compile_definitions(morphcl_tests_cli PRIVATE MORPHCL_EXE="$<TARGET_FILE:morphcl_cli>"
                                                       MORPHCL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_link_libraries(morphcl_tests_cli PRIVATE morphcl morphcl_catch_main)
  add_dependencies(morphcl_tests_cli morphcl_cli)
  catch_discover_tests(morphcl_tests_cli PROPERTIES LABELS cli)
endif()

# A downstream project builds against the installed package.
add_test(NAME package_install
  COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${CMAKE_BINARY_DIR}/package-test/prefix)
add_test(NAME package_downstream
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/downstream
          -DBUILD=${CMAKE_BINARY_DIR}/package-test/build -DPREFIX=${CMAKE_BINARY_DIR}/package-test/prefix
          -DGENERATOR=${CMAKE_GENERATOR} -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run.cmake)
set_tests_properties(package_install PROPERTIES FIXTURES_SETUP morphcl_package LABELS package)
set_tests_properties(package_downstream PROPERTIES FIXTURES_REQUIRED morphcl_package LABELS package)
