cmake_minimum_required(VERSION 3.25)
project(dqpose VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(DQPOSE_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(DQPOSE_TESTS "Build tests and benchmarks" ON)
option(DQPOSE_NATIVE "Tune for the build machine (-march=native)" OFF)
option(DQPOSE_FUZZ "Build the fuzz targets (tests/fuzz; libFuzzer with Clang, corpus replay otherwise)" OFF)

# --- dependencies (Debian 12 packages; tools/dev.sh installs them) ---
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(assimp REQUIRED)
find_package(Freetype REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(DQPOSE_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()

# Debian's OpenImageIO target lists /usr/include/opencv4, which exists only with
# libopencv-core-dev; drop include folders that are not there, or generation fails.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  set(_oiio_keep)
  foreach(_dir IN LISTS _oiio_inc)
    if(_dir MATCHES "\\$<" OR EXISTS "${_dir}")
      list(APPEND _oiio_keep "${_dir}")
    endif()
  endforeach()
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_keep}")
endif()

include(cmake/DqposeSourceList.cmake)

# --- one INTERFACE target carries the warning flags ---
add_library(dqpose_warnings INTERFACE)
add_library(dqpose::warnings ALIAS dqpose_warnings)
target_compile_options(dqpose_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)

add_library(dqpose_options INTERFACE)
add_library(dqpose::options ALIAS dqpose_options)
if(DQPOSE_NATIVE)
  target_compile_options(dqpose_options INTERFACE -march=native)
endif()
if(DQPOSE_SANITIZE)
  target_compile_options(dqpose_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(dqpose_options INTERFACE -fsanitize=address,undefined)
  # Under __SANITIZE_ADDRESS__ Eigen stops trusting glibc's 16-byte malloc alignment and switches
  # to handmade_aligned_malloc, while Debian's static libceres.a (built without ASan) frees the
  # same inline-template allocations with plain free(): a false "bad-free" in Ceres' Eigen
  # sparse Cholesky. Keep Eigen's allocation identical to libceres.a's.
  target_compile_definitions(dqpose_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(DQPOSE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # Coverage instrumentation for libFuzzer in every library; the fuzz targets link the engine.
  target_compile_options(dqpose_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

add_subdirectory(dq)
add_subdirectory(fusion)
add_subdirectory(render)
add_subdirectory(render/plot)
add_subdirectory(tools)
target_link_libraries(dqpose PRIVATE dqpose::plot)

# dqpose --version (version, git commit at configure time) and the install rules / package.
include(cmake/DqposeBuildInfo.cmake)
target_include_directories(dqpose PRIVATE ${DQPOSE_GENERATED_INCLUDE_DIR})
include(cmake/DqposeInstall.cmake)

if(DQPOSE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DQPOSE_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
