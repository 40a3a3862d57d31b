# dlppf: a benchmark and dataset toolkit reproducing Le et al., "6D Pose Estimation with Combined Deep
# Learning and 3D Vision Techniques for a Fast and Accurate Object Grasping".
cmake_minimum_required(VERSION 3.16)
# C is enabled because Debian's PCL config looks for MPI's C bindings (see build notes).
project(dlppf VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(DLPPF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DLPPF_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# The libFuzzer build (tools/fuzz.sh makes it in build-fuzz/): clang, every translation unit with
# AddressSanitizer + UndefinedBehaviorSanitizer (any finding aborts) and libFuzzer's coverage hooks.
option(DLPPF_FUZZ "Build the fuzz targets with libFuzzer, ASan and UBSan (clang only)" OFF)
if(DLPPF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DLPPF_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)
include(cmake/DlppfTargets.cmake)

add_subdirectory(src/core)
add_subdirectory(datasets)
add_subdirectory(src/sim)
add_subdirectory(src/ppf)
add_subdirectory(calibration)
add_subdirectory(src/detect)
add_subdirectory(src/rig)
add_subdirectory(src/pipeline)
add_subdirectory(src/grasp)
add_subdirectory(src/server)
add_subdirectory(eval)
add_subdirectory(tools/dlppf)

# The install tree (cmake --install build --prefix P): the libraries as dlppf::core ... dlppf::grasp_trials,
# their headers under P/include/dlppf (spelled as in the source tree), the dlppf command, and
# P/lib/cmake/dlppf/dlppfConfig.cmake for find_package(dlppf). tests/install builds an outside project on it.
install(DIRECTORY src datasets calibration eval DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dlppf
        FILES_MATCHING PATTERN "*.h" PATTERN "configs" EXCLUDE)
install(TARGETS dlppf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(DLPPF_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dlppf)
install(EXPORT dlppfTargets NAMESPACE dlppf:: DESTINATION ${DLPPF_CMAKE_DIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/dlppfConfig.cmake.in ${CMAKE_BINARY_DIR}/dlppfConfig.cmake
                              INSTALL_DESTINATION ${DLPPF_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/dlppfConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/dlppfConfig.cmake ${CMAKE_BINARY_DIR}/dlppfConfigVersion.cmake
        DESTINATION ${DLPPF_CMAKE_DIR})

if(DLPPF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DLPPF_BUILD_TESTS OR DLPPF_FUZZ)
  add_subdirectory(fuzz)
endif()
if(DLPPF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
