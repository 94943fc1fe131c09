# A project outside btfkit's tree, built against an installed btfkit (the consumer test).
cmake_minimum_required(VERSION 3.20)
project(btfkit_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(btfkit 0.1 CONFIG REQUIRED)
message(STATUS "btfkit ${btfkit_VERSION} from ${btfkit_DIR}")

add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE btfkit::rig btfkit::fitting)
