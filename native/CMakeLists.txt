cmake_minimum_required(VERSION 3.20)
project(fiiray_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FIIRAY_NATIVE_ARCH "Tune for the build machine (-march=native) instead of x86-64-v3" OFF)
option(FIIRAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_package(Threads REQUIRED)

file(GLOB_RECURSE FIIRAY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER FIIRAY_SOURCES EXCLUDE REGEX ".*/bindings/.*")

add_library(fiiray_core STATIC ${FIIRAY_SOURCES})
target_include_directories(fiiray_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fiiray_core PUBLIC Threads::Threads)
target_compile_options(fiiray_core PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)

if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  if(FIIRAY_NATIVE_ARCH)
    set(FIIRAY_ARCH_FLAGS -march=native)
  else()
    set(FIIRAY_ARCH_FLAGS -march=x86-64-v3)
  endif()
endif()
# -ffp-contract=off: fused multiply-adds would round the two products of an edge function
# differently, and neighbouring triangles would no longer agree on their shared edge (leaks).
target_compile_options(fiiray_core PUBLIC ${FIIRAY_ARCH_FLAGS} $<$<CONFIG:Release>:-O3> -fno-math-errno -ffp-contract=off)

if(FIIRAY_SANITIZE)
  target_compile_options(fiiray_core PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer -O1 -g)
  target_link_options(fiiray_core PUBLIC -fsanitize=address,undefined)
endif()

pybind11_add_module(_native MODULE src/bindings/module.cpp)
target_link_libraries(_native PRIVATE fiiray_core)
install(TARGETS _native LIBRARY DESTINATION fiiray)
