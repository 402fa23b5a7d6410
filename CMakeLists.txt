cmake_minimum_required(VERSION 3.22)
project(demsvc VERSION 0.1.0 LANGUAGES C CXX)

# Version recorded in every result: worker/version.cmake writes it at build time (git
# describe of the checkout, or this override for builds without one, e.g. the image).
find_package(Git QUIET)
set(DEMSVC_VERSION_OVERRIDE "" CACHE STRING "Version string to record instead of git describe")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEMSVC_NATIVE "Optimise for this machine's CPU (-march=native)" OFF)
set(DEMSVC_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
option(DEMSVC_BUILD_TESTS "Build the tests and benchmarks" ON)
# libFuzzer builds of tests/fuzz (clang-14 only; tests/fuzz/run.sh): every source compiled with
# the fuzzer's coverage instrumentation, AddressSanitizer and UBSan.
option(DEMSVC_FUZZ "Build tests/fuzz as libFuzzer binaries (clang)" OFF)

set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(DEMSVC_NATIVE)
  add_compile_options(-march=native)
endif()
if(DEMSVC_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -Wno-unknown-warning-option)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DEMSVC_SANITIZE)
  add_compile_options(-fsanitize=${DEMSVC_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${DEMSVC_SANITIZE})
endif()

# Every dependency comes from Debian 12's packages (deploy/install-deps.sh).
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)          # CMake's module: SQLite::SQLite3
find_package(Protobuf REQUIRED)         # CMake's module (Debian ships no protobuf config)
find_package(gRPC CONFIG REQUIRED)
find_package(GDAL CONFIG REQUIRED)       # Debian's libgdal-dev: terrain rasters, GIS outputs
if(DEMSVC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  enable_testing()
endif()

include_directories(${PROJECT_SOURCE_DIR})

add_subdirectory(model)
add_subdirectory(proto)
add_subdirectory(worker)
add_subdirectory(server)
add_subdirectory(client)
if(DEMSVC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
