# dlppf_library(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One static library per module folder, with the project's warning flags. dlppf_X is also dlppf::X, the
# name it has in the install tree's export (cmake/dlppfConfig.cmake.in): `find_package(dlppf)` +
# `target_link_libraries(app dlppf::ppf)`. Headers are spelled from the source root ("src/ppf/ppf.h"), in
# the source tree and under the install prefix's include/dlppf alike.
function(dlppf_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/dlppf>)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  string(REGEX REPLACE "^dlppf_" "" short ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${short})
  add_library(dlppf::${short} ALIAS ${name})
  install(TARGETS ${name} EXPORT dlppfTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# dlppf_test(NAME SOURCES ... DEPS ... [SLOW FILTER]): one GoogleTest binary registered with ctest. SLOW is a
# gtest filter (`Suite.Test:Suite2.*`) of the binary's tests that take more than a few seconds: they are
# labelled `slow`, the others `fast`, and `bash tools/test.sh --fast` runs `ctest -L fast` (the edit loop).
function(dlppf_test name)
  cmake_parse_arguments(ARG "" "SLOW" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_compile_definitions(${name} PRIVATE
      DLPPF_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
      DLPPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      DLPPF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(ARG_SLOW)
    gtest_discover_tests(${name} TEST_FILTER "-${ARG_SLOW}" DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 600 LABELS fast)
    gtest_discover_tests(${name} TEST_FILTER "${ARG_SLOW}" DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 600 LABELS slow)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS fast)
  endif()
endfunction()
