find_package(Catch2 2.13 REQUIRED)
# Test names as written, spaces included (add_test quotes them from CMake 3.19 on).
if(POLICY CMP0110)
  cmake_policy(SET CMP0110 NEW)
endif()
include(Catch)

# Catch's main is compiled once and shared: catch.hpp is the heaviest header in the build.
add_library(morphcl_catch_main OBJECT catch_main.cpp)
target_link_libraries(morphcl_catch_main PUBLIC Catch2::Catch2)
# Every discovered entry runs one test case by its name, with -w NoTests: a name that matches no test case (a ';'
# splits a name into two such entries) fails instead of passing with nothing run. scripts/check_ctest_names.sh
# checks every entry against the binaries' test case names.
set(MORPHCL_CATCH_ARGS -w NoTests)
# A test case that cannot check what it names (a missing prerequisite) ends its run with kSkipReturnCode of
# test_skip.hpp, which ctest then lists as skipped rather than passed.
set(MORPHCL_SKIP_RETURN_CODE 77)

# Tests that need no OpenCL device: I/O, the Eigen reference, error handling. These also run sanitized.
add_executable(morphcl_tests_host
  test_affine_math.cpp
  test_arap_reference.cpp
  test_io_async.cpp
  test_io_frame_writer.cpp
  test_io_glb.cpp
  test_io_inputs.cpp
  test_io_medit.cpp
  test_io_msh.cpp
  test_io_npy.cpp
  test_io_obj.cpp
  test_io_off.cpp
  test_io_output.cpp
  test_io_pc2.cpp
  test_io_ply.cpp
  test_io_polygon.cpp
  test_io_shard.cpp
  test_io_svg.cpp
  test_io_tet_outputs.cpp
  test_io_tetgen.cpp
  test_io_usda.cpp
  test_io_vtu.cpp
  test_blend_reference.cpp
  test_frames.cpp
  test_skeleton.cpp
  test_tet.cpp
  test_differential_reference.cpp
  test_intrinsic_reference.cpp
  test_amg.cpp
  test_batched_pcg.cpp
  test_info.cpp
  test_preview.cpp
  test_progress.cpp
  test_projection.cpp
  test_refinement.cpp
  tinyobj_oracle.cpp
)
target_compile_options(morphcl_tests_host PRIVATE ${MORPHCL_WARNINGS})
if(MORPHCL_SANITIZE)
  # The solver tests instantiate the batched PCG and the multigrid here: -O1 (see the top CMakeLists.txt).
  set_source_files_properties(test_batched_pcg.cpp test_amg.cpp test_projection.cpp test_differential_reference.cpp
                              test_arap_reference.cpp PROPERTIES COMPILE_OPTIONS -O1)
endif()
target_compile_definitions(morphcl_tests_host PRIVATE MORPHCL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                                     MORPHCL_OBJ_CORPUS="${PROJECT_SOURCE_DIR}/fuzz/corpus/obj")
# tinyobjloader is the OBJ reader's oracle (tinyobj_oracle.cpp), linked by the tests alone.
target_link_libraries(morphcl_tests_host PRIVATE morphcl morphcl_cli_parts morphcl_catch_main
                                                 tinyobjloader::tinyobjloader_double)
# Debian's python3-numpy lives in the system interpreter, which another python3 on the PATH may shadow.
find_program(MORPHCL_NUMPY_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
catch_discover_tests(morphcl_tests_host EXTRA_ARGS ${MORPHCL_CATCH_ARGS}
                     PROPERTIES LABELS host SKIP_RETURN_CODE ${MORPHCL_SKIP_RETURN_CODE}
                                ENVIRONMENT "MORPHCL_PYTHON=${MORPHCL_NUMPY_PYTHON}")
# The harness itself: an entry whose name matches no test case exits 2 (not 0); a test case whose prerequisite is
# missing (here numpy: no python3 at all) exits with the skip code, and with MORPHCL_REQUIRE_ALL=1 fails (1).
set(numpy_case "pc2\\, mdd and npy: numpy reads the layouts independently")  # Catch reads a bare ',' as "or"
add_test(NAME "tests: an entry whose name matches no test case fails"
         COMMAND sh -c "\"$0\" 'no test case has this name' -w NoTests > /dev/null; test $? -eq 2"
                 $<TARGET_FILE:morphcl_tests_host>)
add_test(NAME "tests: a missing prerequisite reads as a skip, or as a failure where every one is required"
         COMMAND sh -c "export PATH=/nonexistent MORPHCL_PYTHON=/nonexistent/python3
                        MORPHCL_REQUIRE_ALL=0 \"$0\" \"$1\" -w NoTests > /dev/null;
                        test $? -eq ${MORPHCL_SKIP_RETURN_CODE} &&
                        { MORPHCL_REQUIRE_ALL=1 \"$0\" \"$1\" -w NoTests > /dev/null; test $? -eq 1; }"
                 $<TARGET_FILE:morphcl_tests_host> ${numpy_case})
set_tests_properties("tests: an entry whose name matches no test case fails"
                     "tests: a missing prerequisite reads as a skip, or as a failure where every one is required"
                     PROPERTIES LABELS host)

if(MORPHCL_OPENCL_TESTS)
  add_executable(morphcl_tests_cl
    test_affine_frames.cpp
    test_amg_device.cpp
    test_arap_device.cpp
    test_blend.cpp
    test_device.cpp
    test_differential_device.cpp
    test_gpu_kind.cpp
    test_intrinsic.cpp
    test_kernels_build.cpp
    test_normals.cpp
    test_pcg_device.cpp
    test_resident.cpp
    test_tet_device.cpp
  )
  target_compile_options(morphcl_tests_cl PRIVATE ${MORPHCL_WARNINGS})
  target_link_libraries(morphcl_tests_cl PRIVATE morphcl morphcl_catch_main)
  # The kernels are also compiled offline for every x86 target PoCL may meet (SSE2, AVX2, AVX-512), whatever CPU
  # runs the tests, by clang's OpenCL front end (Debian's clang-14, the LLVM of Debian's PoCL).
  find_program(MORPHCL_OPENCL_CLANG NAMES clang-14 clang)
  if(MORPHCL_OPENCL_CLANG)
    target_compile_definitions(morphcl_tests_cl PRIVATE MORPHCL_OPENCL_CLANG="${MORPHCL_OPENCL_CLANG}")
  else()
    add_test(NAME "kernels: offline x86 builds (clang-14 not found: apt-get install clang-14)"
             COMMAND ${CMAKE_COMMAND} -E false)
    set_tests_properties("kernels: offline x86 builds (clang-14 not found: apt-get install clang-14)"
                         PROPERTIES SKIP_RETURN_CODE 1 LABELS opencl)
  endif()
  catch_discover_tests(morphcl_tests_cl EXTRA_ARGS ${MORPHCL_CATCH_ARGS}
                       PROPERTIES LABELS opencl SKIP_RETURN_CODE ${MORPHCL_SKIP_RETURN_CODE})

  # The command line end to end: exit codes, messages, files.
  add_executable(morphcl_tests_cli test_cli.cpp test_cli_clients.cpp test_cli_outputs.cpp test_cli_shard.cpp test_cli_stream.cpp
                                   test_cli_mpi.cpp
                                   test_cli_skeleton.cpp test_cli_volume.cpp)
  target_compile_options(morphcl_tests_cli PRIVATE ${MORPHCL_WARNINGS})
  # The real clients' scripts, and the virtual environment scripts/setup.sh fills with usd-core and pygltflib.
  target_compile_definitions(morphcl_tests_cli PRIVATE MORPHCL_EXE="$<TARGET_FILE:morphcl_cli>"
                                                       MORPHCL_CLIENT_SCRIPTS="${CMAKE_CURRENT_SOURCE_DIR}/clients"
                                                       MORPHCL_CLIENTS_VENV="${CMAKE_BINARY_DIR}/clients-venv"
                                                       MORPHCL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                                       MORPHCL_PROJECT_VERSION="${PROJECT_VERSION}")
  # The MPI tests run the binary under the launcher that built it ("" when the command line has no MPI).
  if(MORPHCL_WITH_MPI)
    target_compile_definitions(morphcl_tests_cli PRIVATE MORPHCL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  else()
    target_compile_definitions(morphcl_tests_cli PRIVATE MORPHCL_MPIEXEC="")
  endif()
  target_link_libraries(morphcl_tests_cli PRIVATE morphcl morphcl_catch_main)
  add_dependencies(morphcl_tests_cli morphcl_cli)
  catch_discover_tests(morphcl_tests_cli EXTRA_ARGS ${MORPHCL_CATCH_ARGS}
                       PROPERTIES LABELS cli SKIP_RETURN_CODE ${MORPHCL_SKIP_RETURN_CODE})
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

# The Python module (python/): pytest over each of its test files, with the package from this build and the command
# line it is compared with.
if(MORPHCL_WITH_PYTHON)
  execute_process(COMMAND ${MORPHCL_PYTHON_EXECUTABLE} -c "import pytest, numpy, matplotlib"
                  RESULT_VARIABLE missing_python_modules OUTPUT_QUIET ERROR_QUIET)
  file(GLOB python_tests RELATIVE ${CMAKE_SOURCE_DIR}/python/tests ${CMAKE_SOURCE_DIR}/python/tests/test_*.py)
  foreach(file ${python_tests})
    string(REGEX REPLACE "^test_(.*)\\.py$" "\\1" stem ${file})
    if(missing_python_modules)
      # Listed as skipped, and a failure where every prerequisite is required (CI).
      add_test(NAME "python: ${stem}" COMMAND sh -c
               "echo 'needs pytest, numpy and matplotlib: apt-get install python3-pytest python3-numpy python3-matplotlib'; test \"$MORPHCL_REQUIRE_ALL\" = 1 && exit 1; exit ${MORPHCL_SKIP_RETURN_CODE}")
    else()
      add_test(NAME "python: ${stem}"
               COMMAND ${MORPHCL_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                       ${CMAKE_SOURCE_DIR}/python/tests/${file})
    endif()
    set_tests_properties("python: ${stem}" PROPERTIES LABELS python SKIP_RETURN_CODE ${MORPHCL_SKIP_RETURN_CODE}
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MORPHCL_EXE=$<TARGET_FILE:morphcl_cli>")
  endforeach()
endif()
