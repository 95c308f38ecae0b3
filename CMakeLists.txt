cmake_minimum_required(VERSION 3.25)
project(osimskin VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OSIMSKIN_WERROR "Treat warnings as errors (on in CI)" OFF)
option(OSIMSKIN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OSIMSKIN_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(OSIMSKIN_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(pugixml REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
# Rendering and encoding (render/): EGL + libepoxy for headless OpenGL, FFmpeg's libraries for
# MP4/GIF, stb (Debian builds its implementations into libstb) for PNG and text.
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale libavfilter)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# glTF export (export/): meshoptimizer for vertex quantization and compression.
find_package(meshoptimizer REQUIRED)
# Content hashes (core/content_hash): Debian's libxxhash, found through its pkg-config file.
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

add_library(osimskin_warnings INTERFACE)
target_compile_options(osimskin_warnings INTERFACE -Wall -Wextra -Wpedantic -Wnon-virtual-dtor)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(osimskin_warnings INTERFACE -Wshadow=local)
  # GCC 12 reports -Wrestrict on std::string concatenation inside libstdc++ (GCC bug 105329).
  target_compile_options(osimskin_warnings INTERFACE -Wno-restrict)
endif()
if(OSIMSKIN_WERROR)
  target_compile_options(osimskin_warnings INTERFACE -Werror)
endif()

# SuiteSparse CHOLMOD (sparse Cholesky) and UMFPACK (sparse LU) for fit/'s smooth refinement and
# deform/'s eq. 4 solve. Debian's libsuitesparse-dev ships neither CMake nor pkg-config files:
# find them by hand.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(UMFPACK_LIBRARY umfpack)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig)
if(NOT SUITESPARSE_INCLUDE_DIR OR NOT CHOLMOD_LIBRARY OR NOT UMFPACK_LIBRARY OR NOT SUITESPARSECONFIG_LIBRARY)
  message(FATAL_ERROR "SuiteSparse CHOLMOD/UMFPACK not found (cholmod.h, umfpack.h, libcholmod, "
    "libumfpack, libsuitesparseconfig). On Debian: apt-get install libsuitesparse-dev "
    "(scripts/install-deps.sh installs it).")
endif()
add_library(osimskin_suitesparse INTERFACE)
target_include_directories(osimskin_suitesparse INTERFACE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(osimskin_suitesparse INTERFACE ${UMFPACK_LIBRARY} ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

if(OSIMSKIN_BUILD_TESTS OR OSIMSKIN_BUILD_BENCH)
  find_package(GTest REQUIRED)  # the test support (tests/support/) reports through it
endif()
if(OSIMSKIN_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

# The library, one static target per layer (src/osimskin/<layer>/, the pipeline's steps in
# src/osimskin/README.md), each linking only the layers below it and the libraries it names, so
# that a call into a higher layer, or into a library a layer does not declare (OpenGL from io),
# fails to link that layer's tests; cmake/check_layers.cmake fails the build on an include that
# looks up the order. `osimskin` is all of them. Each layer's tests (<layer>/*_test.cpp) are
# one executable, osimskin_<layer>_tests, linked against that layer alone.
set(OSIMSKIN_LAYERS core geometry io osim body fit deform muscle frames render export)
set(OSIMSKIN_LIB_SOURCES "")
function(osimskin_layer layer)
  cmake_parse_arguments(L "" "" "LAYERS;LIBS;PRIVATE_LIBS;TEST_LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/osimskin/${layer}/*.cpp)
  set(tests ${sources})
  list(FILTER sources EXCLUDE REGEX "_test\\.cpp$")
  list(FILTER tests INCLUDE REGEX "_test\\.cpp$")
  set(OSIMSKIN_LIB_SOURCES ${OSIMSKIN_LIB_SOURCES} ${sources} PARENT_SCOPE)
  list(TRANSFORM L_LAYERS PREPEND osimskin_)
  add_library(osimskin_${layer} STATIC ${sources})
  target_include_directories(osimskin_${layer} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(osimskin_${layer} PUBLIC ${L_LAYERS} ${L_LIBS} PRIVATE osimskin_warnings ${L_PRIVATE_LIBS})
  target_compile_definitions(osimskin_${layer} PRIVATE OSIMSKIN_VERSION="${PROJECT_VERSION}")
  if(OSIMSKIN_BUILD_TESTS AND tests)
    add_executable(osimskin_${layer}_tests ${tests})
    target_link_libraries(osimskin_${layer}_tests PRIVATE osimskin_${layer} osimskin_test_support ${L_TEST_LIBS}
      GTest::gtest GTest::gtest_main osimskin_warnings)
    gtest_discover_tests(osimskin_${layer}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

osimskin_layer(core LIBS Eigen3::Eigen fmt::fmt PRIVATE_LIBS PkgConfig::XXHASH)
osimskin_layer(geometry LAYERS core)
osimskin_layer(io LAYERS geometry core LIBS pugixml::pugixml PRIVATE_LIBS ZLIB::ZLIB)
osimskin_layer(osim LAYERS io core LIBS pugixml::pugixml)
osimskin_layer(body LAYERS io core LIBS nlohmann_json::nlohmann_json)
osimskin_layer(fit LAYERS body osim geometry io core LIBS nlohmann_json::nlohmann_json PRIVATE_LIBS osimskin_suitesparse
  TEST_LIBS osimskin_test_bodies)
osimskin_layer(deform LAYERS fit osim geometry io core PRIVATE_LIBS osimskin_suitesparse TEST_LIBS osimskin_test_bodies)
osimskin_layer(muscle LAYERS fit osim io core TEST_LIBS osimskin_test_bodies)
osimskin_layer(frames LAYERS muscle deform fit osim geometry io core LIBS nlohmann_json::nlohmann_json TEST_LIBS osimskin_test_bodies)
osimskin_layer(render LAYERS frames muscle deform fit osim geometry core TEST_LIBS osimskin_test_bodies
  PRIVATE_LIBS PkgConfig::EGL PkgConfig::EPOXY PkgConfig::FFMPEG PkgConfig::STB Threads::Threads meshoptimizer::meshoptimizer)
osimskin_layer(export LAYERS muscle fit osim io core LIBS nlohmann_json::nlohmann_json PRIVATE_LIBS meshoptimizer::meshoptimizer)
# The fall-back search for the shared data (beside the source tree): one file knows the path, so
# that a moved checkout recompiles only it.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/osimskin/core/data_dir.cpp PROPERTIES
  COMPILE_DEFINITIONS OSIMSKIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_library(osimskin INTERFACE)
foreach(layer IN LISTS OSIMSKIN_LAYERS)
  target_link_libraries(osimskin INTERFACE osimskin_${layer})
endforeach()

# What the tests and benchmarks share (tests/support/, included as "support/..."): the shared
# data's and the repository's paths and input-error checks (core only), and the bodies tests and
# benchmarks deform: synthetic ones and the fitted gait2392 walk (fit).
if(OSIMSKIN_BUILD_TESTS OR OSIMSKIN_BUILD_BENCH)
  add_library(osimskin_test_support STATIC EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/tests/support/test_data.cpp
    ${PROJECT_SOURCE_DIR}/tests/support/fuzz_corpus.cpp)
  target_include_directories(osimskin_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(osimskin_test_support PUBLIC osimskin_core PRIVATE GTest::gtest osimskin_warnings)
  target_compile_definitions(osimskin_test_support PRIVATE OSIMSKIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_library(osimskin_test_bodies STATIC EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/tests/support/synthetic_body.cpp
    ${PROJECT_SOURCE_DIR}/tests/support/gait2392_walk.cpp)
  target_link_libraries(osimskin_test_bodies PUBLIC osimskin_test_support osimskin_fit PRIVATE osimskin_warnings)
endif()

# The order above, checked on every build: a layer's sources include only its own and lower
# layers' headers.
string(REPLACE ";" "," OSIMSKIN_LAYER_LIST "${OSIMSKIN_LAYERS};app")
file(GLOB_RECURSE OSIMSKIN_ALL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/osimskin/*.cpp
  ${PROJECT_SOURCE_DIR}/src/osimskin/*.hpp)
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/generated/layers.checked
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/src/osimskin -DLAYERS=${OSIMSKIN_LAYER_LIST}
          -DSTAMP=${PROJECT_BINARY_DIR}/generated/layers.checked -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  DEPENDS ${OSIMSKIN_ALL_SOURCES} ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the layers' includes")
add_custom_target(osimskin_layers_checked ALL DEPENDS ${PROJECT_BINARY_DIR}/generated/layers.checked)

# Cached fits are keyed by a hash of every source a fit's result depends on (fit, body templates,
# the model reading and kinematics under it, the core, geometry and io layers, deform), so that a
# changed source, and only that, invalidates them.
set(OSIMSKIN_FIT_HASH_SOURCES ${OSIMSKIN_LIB_SOURCES})
list(FILTER OSIMSKIN_FIT_HASH_SOURCES INCLUDE REGEX "/(fit|body|osim|core|geometry|io|deform)/")
file(GLOB_RECURSE OSIMSKIN_FIT_HASH_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/osimskin/fit/*.hpp
  ${PROJECT_SOURCE_DIR}/src/osimskin/body/*.hpp)
list(APPEND OSIMSKIN_FIT_HASH_SOURCES ${OSIMSKIN_FIT_HASH_HEADERS})
list(SORT OSIMSKIN_FIT_HASH_SOURCES)
string(REPLACE ";" "\n" OSIMSKIN_FIT_HASH_LIST "${OSIMSKIN_FIT_HASH_SOURCES}")
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/fit_hash_sources.txt CONTENT "${OSIMSKIN_FIT_HASH_LIST}\n")
add_custom_command(
  OUTPUT ${PROJECT_BINARY_DIR}/generated/osimskin/fit_sources_hash.hpp
  COMMAND ${CMAKE_COMMAND} -DLIST=${PROJECT_BINARY_DIR}/generated/fit_hash_sources.txt
          -DOUT=${PROJECT_BINARY_DIR}/generated/osimskin/fit_sources_hash.hpp -P ${PROJECT_SOURCE_DIR}/cmake/hash_sources.cmake
  DEPENDS ${OSIMSKIN_FIT_HASH_SOURCES} ${PROJECT_SOURCE_DIR}/cmake/hash_sources.cmake
  COMMENT "Hashing the fit's sources")
target_sources(osimskin_fit PRIVATE ${PROJECT_BINARY_DIR}/generated/osimskin/fit_sources_hash.hpp)
target_include_directories(osimskin_fit PRIVATE ${PROJECT_BINARY_DIR}/generated)

# The command line: one executable with subcommands.
file(GLOB OSIMSKIN_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/osimskin/app/*.cpp)
list(FILTER OSIMSKIN_APP_SOURCES EXCLUDE REGEX "_test\\.cpp$")
add_executable(osimskin_cli ${OSIMSKIN_APP_SOURCES})
set_target_properties(osimskin_cli PROPERTIES OUTPUT_NAME osimskin)
target_link_libraries(osimskin_cli PRIVATE osimskin CLI11::CLI11 pugixml::pugixml osimskin_warnings)
target_compile_definitions(osimskin_cli PRIVATE OSIMSKIN_VERSION="${PROJECT_VERSION}")
# The desktop viewer (`osimskin view`): a GLFW window with Dear ImGui controls (Debian builds
# ImGui's GLFW and OpenGL 3 backends into libimgui).
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
target_link_libraries(osimskin_cli PRIVATE PkgConfig::GLFW PkgConfig::IMGUI PkgConfig::EPOXY PkgConfig::FFMPEG)

# The web page template for `export -o page.html`: three.js and the page bundled by npm
# (web/), built when its sources change, read by the CLI from the build tree.
option(OSIMSKIN_BUILD_WEB "Build the web page template for `export -o page.html` (needs node and npm)" ON)
if(OSIMSKIN_BUILD_WEB)
  find_program(OSIMSKIN_NPM npm REQUIRED)
  file(GLOB OSIMSKIN_WEB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/src/*)
  set(OSIMSKIN_WEB_PAGE ${CMAKE_BINARY_DIR}/web/osimskin-page.html)
  add_custom_command(OUTPUT ${OSIMSKIN_WEB_PAGE}
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/web-build.sh ${OSIMSKIN_WEB_PAGE}
    DEPENDS ${OSIMSKIN_WEB_SOURCES} ${PROJECT_SOURCE_DIR}/web/build.mjs
            ${PROJECT_SOURCE_DIR}/web/package.json ${PROJECT_SOURCE_DIR}/web/package-lock.json
    COMMENT "Building the web page template (npm)" VERBATIM)
  add_custom_target(osimskin_web ALL DEPENDS ${OSIMSKIN_WEB_PAGE})
  add_dependencies(osimskin_cli osimskin_web)
  target_compile_definitions(osimskin_cli PRIVATE OSIMSKIN_WEB_PAGE="${OSIMSKIN_WEB_PAGE}")
endif()

if(OSIMSKIN_BUILD_TESTS)
  # The end-to-end tests (tests/*.cpp): the program on real data.
  file(GLOB OSIMSKIN_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*_test.cpp)
  add_executable(osimskin_cli_tests ${OSIMSKIN_CLI_TEST_SOURCES})
  target_link_libraries(osimskin_cli_tests PRIVATE osimskin osimskin_test_bodies pugixml::pugixml GTest::gtest
    GTest::gtest_main osimskin_warnings)
  target_compile_definitions(osimskin_cli_tests PRIVATE OSIMSKIN_CLI="$<TARGET_FILE:osimskin_cli>")
  add_dependencies(osimskin_cli_tests osimskin_cli)  # they run it
  gtest_discover_tests(osimskin_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  # All the test programs, for `--target osimskin_tests`.
  add_custom_target(osimskin_tests)
  foreach(layer IN LISTS OSIMSKIN_LAYERS)
    if(TARGET osimskin_${layer}_tests)
      add_dependencies(osimskin_tests osimskin_${layer}_tests)
    endif()
  endforeach()
  add_dependencies(osimskin_tests osimskin_cli_tests)
  # Every C++ source as .clang-format lays it out (scripts/format.sh formats them).
  find_program(OSIMSKIN_CLANG_FORMAT NAMES clang-format-14 clang-format)
  if(OSIMSKIN_CLANG_FORMAT)
    add_test(NAME format_check COMMAND ${PROJECT_SOURCE_DIR}/scripts/format.sh --check)
  endif()
  if(OSIMSKIN_BUILD_WEB)
    # The page in headless Chromium and the Khronos glTF validator (web/test).
    add_test(NAME web_page_tests COMMAND ${PROJECT_SOURCE_DIR}/scripts/web-test.sh ${CMAKE_BINARY_DIR})
    set_tests_properties(web_page_tests PROPERTIES TIMEOUT 900)
  endif()
endif()

if(OSIMSKIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB OSIMSKIN_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  if(OSIMSKIN_BENCH_SOURCES)
    add_executable(osimskin_bench ${OSIMSKIN_BENCH_SOURCES})
    target_link_libraries(osimskin_bench PRIVATE osimskin osimskin_test_bodies benchmark::benchmark
      benchmark::benchmark_main osimskin_warnings)
  endif()
endif()

if(OSIMSKIN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
