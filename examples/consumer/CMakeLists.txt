# A project outside the OAT tree that uses an installed OAT through find_package.
cmake_minimum_required(VERSION 3.22)
project(oat_consumer LANGUAGES CXX)
find_package(oat REQUIRED)
add_executable(oat_consumer main.cc)
target_link_libraries(oat_consumer PRIVATE oat::trajectory)
