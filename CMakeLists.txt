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
# Developer aid: a regex; when set, only library and test sources whose path matches it (and
# core/) are built, so one part can be worked on while another is half-written.
set(OSIMSKIN_ONLY "" CACHE STRING "Build only sources matching this regex (plus core/)")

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

# The library: every .cpp under src/osimskin except tests (*_test.cpp) and the app layer.
file(GLOB_RECURSE OSIMSKIN_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/osimskin/*.cpp)
list(FILTER OSIMSKIN_LIB_SOURCES EXCLUDE REGEX "_test\\.cpp$")
list(FILTER OSIMSKIN_LIB_SOURCES EXCLUDE REGEX "/app/")
if(OSIMSKIN_ONLY)
  list(FILTER OSIMSKIN_LIB_SOURCES INCLUDE REGEX "(/core/|${OSIMSKIN_ONLY})")
endif()
add_library(osimskin STATIC ${OSIMSKIN_LIB_SOURCES})
target_include_directories(osimskin PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(osimskin
  PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
  PUBLIC pugixml::pugixml
  PRIVATE ZLIB::ZLIB osimskin_warnings
  PRIVATE PkgConfig::EGL PkgConfig::EPOXY PkgConfig::FFMPEG PkgConfig::STB Threads::Threads meshoptimizer::meshoptimizer)
target_link_libraries(osimskin PRIVATE PkgConfig::XXHASH)
target_compile_definitions(osimskin PRIVATE OSIMSKIN_VERSION="${PROJECT_VERSION}")

# Cached fits are keyed by a hash of every source a fit's result depends on (fit, body templates,
# the model reading and kinematics under it, the core and io layers, deform's geometry tests), so
# that a changed source, and only that, invalidates them.
set(OSIMSKIN_FIT_HASH_SOURCES ${OSIMSKIN_LIB_SOURCES})
list(FILTER OSIMSKIN_FIT_HASH_SOURCES INCLUDE REGEX "/(fit|body|osim|core|io|deform)/")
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
target_sources(osimskin PRIVATE ${PROJECT_BINARY_DIR}/generated/osimskin/fit_sources_hash.hpp)
target_include_directories(osimskin PRIVATE ${PROJECT_BINARY_DIR}/generated)

# SuiteSparse CHOLMOD (sparse Cholesky) and UMFPACK (sparse LU) for deform/'s eq. 4 solve.
# Debian's libsuitesparse-dev ships neither CMake nor pkg-config files: find them by hand.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(UMFPACK_LIBRARY umfpack)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig)
if(NOT SUITESPARSE_INCLUDE_DIR OR NOT CHOLMOD_LIBRARY OR NOT UMFPACK_LIBRARY OR NOT SUITESPARSECONFIG_LIBRARY)
  message(FATAL_ERROR "SuiteSparse CHOLMOD/UMFPACK not found (cholmod.h, umfpack.h, libcholmod, "
    "libumfpack, libsuitesparseconfig). On Debian: apt-get install libsuitesparse-dev "
    "(scripts/install-deps.sh installs it).")
endif()
target_include_directories(osimskin PRIVATE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(osimskin PRIVATE ${UMFPACK_LIBRARY} ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

# The command line: one executable with subcommands.
file(GLOB OSIMSKIN_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/osimskin/app/*.cpp)
list(FILTER OSIMSKIN_APP_SOURCES EXCLUDE REGEX "_test\\.cpp$")
if(OSIMSKIN_ONLY)
  add_executable(osimskin_cli EXCLUDE_FROM_ALL ${OSIMSKIN_APP_SOURCES})  # a partial library cannot link it
else()
  add_executable(osimskin_cli ${OSIMSKIN_APP_SOURCES})
endif()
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
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE OSIMSKIN_TEST_SOURCES CONFIGURE_DEPENDS
    ${PROJECT_SOURCE_DIR}/src/osimskin/*_test.cpp ${PROJECT_SOURCE_DIR}/tests/*.cpp)
  if(OSIMSKIN_ONLY)
    list(FILTER OSIMSKIN_TEST_SOURCES INCLUDE REGEX "(/core/|${OSIMSKIN_ONLY})")
  endif()
  add_executable(osimskin_tests ${OSIMSKIN_TEST_SOURCES})
  target_link_libraries(osimskin_tests PRIVATE osimskin pugixml::pugixml GTest::gtest GTest::gtest_main osimskin_warnings)
  target_compile_definitions(osimskin_tests PRIVATE OSIMSKIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    OSIMSKIN_CLI="$<TARGET_FILE:osimskin_cli>")
  if(NOT OSIMSKIN_ONLY)
    add_dependencies(osimskin_tests osimskin_cli)  # the end-to-end tests run it
  endif()
  include(GoogleTest)
  gtest_discover_tests(osimskin_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  if(OSIMSKIN_BUILD_WEB AND NOT OSIMSKIN_ONLY)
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
    target_link_libraries(osimskin_bench PRIVATE osimskin benchmark::benchmark benchmark::benchmark_main osimskin_warnings)
    target_compile_definitions(osimskin_bench PRIVATE OSIMSKIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()

if(OSIMSKIN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
