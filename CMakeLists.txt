cmake_minimum_required(VERSION 3.25)
project(lipmotion VERSION 0.1.0 DESCRIPTION "Realistic lip movements from speech" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Portable by default: the same binary and the same model bytes on every x86-64 machine. ON lets the
# hot loops use every vector instruction of the building CPU (docs/PERFORMANCE.md says what it buys).
option(LIPMOTION_NATIVE "Optimise for the building machine's CPU" OFF)
option(LIPMOTION_BUILD_TESTS "Build the test suite" ON)
option(LIPMOTION_BUILD_BENCH "Build the benchmarks" ON)
# The C library (capi/, docs/LIBRARY.md); the stages it links are then built position-independent.
option(LIPMOTION_BUILD_CAPI "Build the C library liblipmotion" ON)
# The suite under AddressSanitizer and UndefinedBehaviorSanitizer (.ci/run builds it so), and the
# libFuzzer programs of fuzz/ (clang only; sanitized too).
option(LIPMOTION_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LIPMOTION_FUZZ "Build the libFuzzer programs of fuzz/ (needs clang)" OFF)
# The drivers behind docs/experiments' figures: not part of the product; .ci/run builds them so
# that they keep compiling against the stages.
option(LIPMOTION_BUILD_EXPERIMENTS "Build the experiment drivers of docs/experiments" OFF)

# ccache, when installed, makes rebuilds and further work trees of the same sources cheap; paths
# are taken relative to the source tree so that separate clones share the cache.
find_program(LIPMOTION_CCACHE ccache)
if(LIPMOTION_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} ${LIPMOTION_CCACHE})
endif()

add_compile_options(-Wall -Wextra)
if(LIPMOTION_NATIVE)
  add_compile_options(-march=native)
endif()
# GCC 12's AVX-512 intrinsics make -Wmaybe-uninitialized fire inside Eigen's kernels (GCC bug
# 105593, fixed in GCC 13): false positives that would bury real warnings.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-maybe-uninitialized)
endif()

if(LIPMOTION_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LIPMOTION_FUZZ needs clang (CXX=clang++ cmake ...): libFuzzer is part of clang")
  endif()
  set(LIPMOTION_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(LIPMOTION_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)

# The pipeline's stages, in the order data flows through them: one static library each
# (lipmotion_<stage>), linking only stages before it.
set(LIPMOTION_STAGES core media audio phonetics track align face export dynamics eval synth speaker web survey serve)

# Install folders (bin, lib, share …) for the install rules of app/ and capi/ and below.
include(GNUInstallDirs)

add_subdirectory(src)
add_subdirectory(app)
if(LIPMOTION_BUILD_CAPI)
  add_subdirectory(capi)
endif()

if(LIPMOTION_BUILD_TESTS OR LIPMOTION_FUZZ)
  add_subdirectory(fuzz)
endif()
if(LIPMOTION_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LIPMOTION_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(LIPMOTION_BUILD_EXPERIMENTS)
  add_subdirectory(docs/experiments)
endif()

# `cmake --install build [--prefix P]`: the program, and the shipped GRID s1 speaker as the default
# speaker that the model resolver finds from the program's own path (src/core/speaker_locator.hpp).
install(TARGETS lipmotion RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY models/grid_s1/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lipmotion/speakers/default)

# `cpack -G DEB` (in the build folder): a Debian package of everything `cmake --install` puts in
# /usr. Its Depends come from the libraries the installed binaries link (dpkg-shlibdeps, from
# dpkg-dev), plus eSpeak NG's library, which synth/espeak_library.cpp loads at run time.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME lipmotion)
set(CPACK_PACKAGE_VENDOR lipmotion)
set(CPACK_PACKAGE_CONTACT "lipmotion maintainers <lipmotion@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
    "Learns how one person's face moves when they speak, from video, and animates that face for new speech\n(text, recorded or live audio): video, face parameters, Rhubarb mouth cues, visemes and ARKit blendshapes.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libespeak-ng1")
# The aligner's pronunciation dictionary (recorded speech with its words) and dlib's landmark model
# (tracking video, building a speaker); animating text needs neither.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "pocketsphinx-en-us, libdlib-data")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "gnuplot-nox")
include(CPack)
