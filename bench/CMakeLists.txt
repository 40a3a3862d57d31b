find_package(benchmark REQUIRED)
add_executable(core_bench core_bench.cc)
target_link_libraries(core_bench PRIVATE dlppf_core benchmark::benchmark ${PCL_LIBRARIES})
target_include_directories(core_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(core_bench PRIVATE ${PCL_DEFINITIONS} DLPPF_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
target_compile_options(core_bench PRIVATE -Wall -Wextra)

add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE dlppf_rig benchmark::benchmark)
target_compile_options(sim_bench PRIVATE -Wall -Wextra)

add_executable(ppf_bench ppf_bench.cc)
target_link_libraries(ppf_bench PRIVATE dlppf_ppf dlppf_objects benchmark::benchmark)
target_compile_options(ppf_bench PRIVATE -Wall -Wextra)
