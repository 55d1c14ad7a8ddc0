# A project outside the rescuemap build that uses the installed package, as a
# user's would: scripts/test_consumer.sh installs rescuemap into a scratch prefix
# and builds this against it. Built without -march=native on purpose: the
# package's public types must lay out the same for such a consumer (see
# docs/architecture.md, "The installed package").
cmake_minimum_required(VERSION 3.25)
project(rescuemap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(rescuemap 0.1 REQUIRED)
add_executable(register_two_clouds register_two_clouds.cpp)
target_link_libraries(register_two_clouds PRIVATE rescuemap::rescuemap rescuemap::io)
target_compile_options(register_two_clouds PRIVATE -Wall -Wextra -Werror)
