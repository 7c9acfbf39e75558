# A downstream project using the installed package, as a user would.
cmake_minimum_required(VERSION 3.16)
project(VolumeOpticsDownstream CXX)
find_package(VolumeOptics REQUIRED)
add_executable(downstream main.cxx)
target_link_libraries(downstream PRIVATE VolumeOptics::VolumeOptics)
