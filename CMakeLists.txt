cmake_minimum_required(VERSION 3.25)
project(magvis VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MAGVIS_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MAGVIS_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(MAGVIS_BUILD_APPS "Build the magvis command line (and its tests)" ON)
option(MAGVIS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(MAGVIS_TEST_LABELS "" CACHE STRING "Build only the tests with one of these labels (a ;-list; empty: all)")
option(MAGVIS_PCH "Precompiled headers (the standard library, Eigen, GoogleTest)" ON)
option(MAGVIS_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; scripts/fuzz.sh)" OFF)

add_library(magvis_warnings INTERFACE)
target_compile_options(magvis_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion)
# -pthread on every target (threads: vision, net; LCM's and glib's flags carry
# it too), so that every translation unit has the same predefined macros and
# the precompiled headers fit them all.
target_compile_options(magvis_warnings INTERFACE -pthread)
target_link_options(magvis_warnings INTERFACE -pthread)
if(MAGVIS_SANITIZE)
  target_compile_options(magvis_warnings INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(magvis_warnings INTERFACE -fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_SOURCE_DIR}/cmake" /usr/share/cmake/geographiclib)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GeographicLib REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# FFTW's threads (libfftw3_threads, part of Debian's libfftw3-dev; it has no
# pkg-config file of its own): multithreaded continuation.
find_library(MAGVIS_FFTW3_THREADS_LIBRARY fftw3_threads REQUIRED)
# matio (MATLAB v5 .mat flight files; Debian libmatio-dev).
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# GDAL 3.6 (raster maps and orthophotos; Debian libgdal-dev, its CMake package).
find_package(GDAL 3.6 CONFIG REQUIRED)
# LCM 1.3 (the net module only). Its pkg-config file requires glib-2.0 and
# gthread-2.0 (libglib2.0-dev); lcm-gen turns the message definitions into
# C++ headers at build time.
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(MAGVIS_LCM_GEN lcm-gen REQUIRED)
# OpenCV 4.6 from Debian's per-module packages (the vision module only):
# libopencv-{core,imgproc,features2d,calib3d,imgcodecs,flann}-dev ship no CMake
# package file, so the headers and libraries are found directly.
find_path(MAGVIS_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(magvis_opencv INTERFACE)
target_include_directories(magvis_opencv SYSTEM INTERFACE ${MAGVIS_OPENCV_INCLUDE_DIR})
foreach(m calib3d features2d flann imgcodecs imgproc core)
  find_library(MAGVIS_OPENCV_${m}_LIBRARY opencv_${m} REQUIRED)
  target_link_libraries(magvis_opencv INTERFACE ${MAGVIS_OPENCV_${m}_LIBRARY})
endforeach()

include(MagvisModule)
if(MAGVIS_PCH)
  magvis_pch_target(magvis_pch_lib DEPS Eigen3::Eigen HEADERS ${MAGVIS_PCH_STD} <Eigen/Core> <Eigen/Geometry>)
endif()

add_subdirectory(src/magvis)
if(MAGVIS_BUILD_APPS)
  add_subdirectory(apps/magvis)
endif()

if(MAGVIS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(MAGVIS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
