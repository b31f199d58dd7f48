# The compiled core of mintet: built by scikit-build-core when the package is installed.
cmake_minimum_required(VERSION 3.18...3.31)

# Languages are enabled only after the check below, so that a machine without a
# C++ compiler gets one sentence that says so instead of CMake's generic error.
project(mintet_core LANGUAGES NONE)
include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(FATAL_ERROR
    "mintet needs a C++17 compiler to build its core (mintet/core), and none was found: "
    "install g++ or clang++ (Debian: apt-get install g++) and run the install again.")
endif()
enable_language(CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# One source per line: a new part adds its file here and its bind_* call in binding.cpp.
nanobind_add_module(_core NB_STATIC
  binding.cpp
  binding_geometry.cpp
  binding_tetra.cpp
  binding_search.cpp
  predicates.cpp
  problem.cpp
  tetra.cpp
  crossover.cpp
  initial.cpp
  mutation.cpp
  population.cpp
  ga.cpp
  anneal.cpp
  memetic.cpp
  localsearch.cpp
  pricing.cpp binding_pricing.cpp)
# No -ffast-math or FMA contraction: the float filter's error bound assumes
# IEEE round-to-nearest evaluation of exactly the written expression.
target_compile_options(_core PRIVATE -O2 -ffp-contract=off)
install(TARGETS _core LIBRARY DESTINATION mintet)

# The type stub mintet/_core.pyi, generated from the built module by nanobind's stubgen
# and installed beside it (tests/mutation.py turns it off: its mutants need no stubs).
option(MINTET_STUBS "generate and install the _core.pyi type stub" ON)
if(MINTET_STUBS)
  nanobind_add_stub(_core_stub
    MODULE _core
    OUTPUT _core.pyi
    PYTHON_PATH $<TARGET_FILE_DIR:_core>
    DEPENDS _core)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi DESTINATION mintet)
endif()
