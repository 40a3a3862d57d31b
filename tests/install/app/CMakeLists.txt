# A program outside the dlppf tree, built against an install prefix: find_package + dlppf::ppf only.
cmake_minimum_required(VERSION 3.16)
project(dlppf_install_app LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(dlppf 0.1 REQUIRED)
add_executable(app app.cc)
target_link_libraries(app PRIVATE dlppf::ppf dlppf::objects)
