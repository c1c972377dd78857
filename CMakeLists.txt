cmake_minimum_required(VERSION 3.21)
project(geomesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GEOMESH_BUILD_TESTS "Build the tests" ON)
option(GEOMESH_BUILD_TOOLS "Build the gm-* tools" ON)
option(GEOMESH_WERROR "Treat warnings as errors" OFF)
option(GEOMESH_EXPENSIVE_CHECKS "Enable GM_EXPENSIVE_CHECK invariant checks" OFF)
set(GEOMESH_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address;undefined")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Warnings live on an interface target, not in global flags.
add_library(geomesh_warnings INTERFACE)
target_compile_options(geomesh_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local)
# GCC 12 reports false -Wrestrict positives inside libstdc++ for "literal" + std::string
# (GCC bug 105329); they are not in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(geomesh_warnings INTERFACE -Wno-restrict)
endif()
if(GEOMESH_WERROR)
  target_compile_options(geomesh_warnings INTERFACE -Werror)
endif()

add_library(geomesh_sanitize INTERFACE)
if(GEOMESH_SANITIZE)
  string(REPLACE ";" "," _gm_san "${GEOMESH_SANITIZE}")
  target_compile_options(geomesh_sanitize INTERFACE -fsanitize=${_gm_san} -fno-omit-frame-pointer)
  target_link_options(geomesh_sanitize INTERFACE -fsanitize=${_gm_san})
endif()

# Third-party packages (Debian). OpenMesh ships targets without a version file.
find_package(OpenMesh REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CGAL REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# segyio's CMake config is broken on Debian: find the library directly.
find_library(SEGYIO_LIBRARY NAMES segyio)
find_path(SEGYIO_INCLUDE_DIR NAMES segyio/segy.h)
find_library(TETGEN_LIBRARY NAMES tet)
find_path(TETGEN_INCLUDE_DIR NAMES tetgen.h)

add_subdirectory(libgeomesh)
if(GEOMESH_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(GEOMESH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
