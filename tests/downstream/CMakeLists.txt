# A downstream project: what a user writes to use the installed library.
cmake_minimum_required(VERSION 3.16)
project(morphcl_downstream LANGUAGES CXX)
find_package(morphcl REQUIRED)
add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE morphcl::morphcl)
