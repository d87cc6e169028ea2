# The Python module morphcl (python/morphcl/__init__.py over the native part _morphcl, python/src/module.cpp).
# Built two ways: by the main build (MORPHCL_PYTHON=AUTO|ON), into <build>/python/morphcl/ where the tests import it;
# and by `pip install ./python` (scikit-build-core), where this file is the top level and builds the library too.
cmake_minimum_required(VERSION 3.16)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(morphcl_python LANGUAGES CXX)
  set(MORPHCL_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(MORPHCL_BUILD_BENCH OFF CACHE BOOL "" FORCE)
  set(MORPHCL_MPI OFF CACHE STRING "" FORCE)
  set(MORPHCL_PYTHON OFF CACHE STRING "" FORCE)  # the parent must not add this folder again
  # Only the library is built (the module depends on it); only the module is installed (component python).
  add_subdirectory(.. morphcl EXCLUDE_FROM_ALL)
  set(MORPHCL_PYTHON_REQUIRED ON)
elseif(MORPHCL_PYTHON STREQUAL "ON")
  set(MORPHCL_PYTHON_REQUIRED ON)
else()
  set(MORPHCL_PYTHON_REQUIRED OFF)
endif()

# The interpreter: pip's (scikit-build-core sets Python_EXECUTABLE), else Debian's, where python3-numpy and
# python3-pytest are (another python3 first on the PATH may lack them).
if(NOT DEFINED Python_EXECUTABLE AND NOT DEFINED SKBUILD)
  find_program(MORPHCL_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(MORPHCL_SYSTEM_PYTHON)
    set(Python_EXECUTABLE ${MORPHCL_SYSTEM_PYTHON})
  endif()
endif()
if(DEFINED SKBUILD)
  # pip's build environment has pybind11 from PyPI (pyproject.toml): take it over a system one, which may predate
  # numpy 2.
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  execute_process(COMMAND ${Python_EXECUTABLE} -m pybind11 --cmakedir OUTPUT_VARIABLE pybind11_DIR
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
if(MORPHCL_PYTHON_REQUIRED)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG REQUIRED)
else()
  find_package(Python 3.9 QUIET COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "morphcl: Python module: OFF (needs python3-dev and pybind11-dev)")
  set(MORPHCL_WITH_PYTHON OFF PARENT_SCOPE)
  return()
endif()
message(STATUS "morphcl: Python module: ON, for ${Python_EXECUTABLE} (${Python_VERSION})")

pybind11_add_module(_morphcl src/module.cpp)
target_link_libraries(_morphcl PRIVATE morphcl::morphcl)
target_compile_options(_morphcl PRIVATE ${MORPHCL_WARNINGS})
if(DEFINED SKBUILD_PROJECT_VERSION)
  set(version ${SKBUILD_PROJECT_VERSION})
else()
  set(version ${morphcl_VERSION})
endif()
target_compile_definitions(_morphcl PRIVATE MORPHCL_VERSION="${version}")

if(DEFINED SKBUILD)
  install(TARGETS _morphcl LIBRARY DESTINATION morphcl COMPONENT python)
else()
  # The package in the build tree: the native module beside a copy of __init__.py (kept up to date by the build).
  set(package_dir ${CMAKE_BINARY_DIR}/python/morphcl)
  set_target_properties(_morphcl PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
  add_custom_command(OUTPUT ${package_dir}/__init__.py
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/morphcl/__init__.py ${package_dir}/__init__.py
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/morphcl/__init__.py
    COMMENT "Copying the morphcl Python package into the build")
  add_custom_target(morphcl_python_package ALL DEPENDS ${package_dir}/__init__.py)
  add_dependencies(_morphcl morphcl_python_package)
  set(MORPHCL_WITH_PYTHON ON PARENT_SCOPE)
  set(MORPHCL_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
endif()
