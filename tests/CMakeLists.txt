include(GoogleTest)
find_package(GTest REQUIRED)
add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(objects)
add_subdirectory(sim)
add_subdirectory(rig)
add_subdirectory(eval)
add_subdirectory(ppf)
add_subdirectory(calibration)
add_subdirectory(detect)
add_subdirectory(pipeline)
add_subdirectory(grasp)
add_subdirectory(server)

# find_package(dlppf) from an install prefix: an outside project configured, built and run against it.
add_test(NAME install_find_package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/install_test)
set_tests_properties(install_find_package PROPERTIES TIMEOUT 600 LABELS slow)
