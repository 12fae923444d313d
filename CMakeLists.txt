cmake_minimum_required(VERSION 3.22)
project(gombf VERSION 0.1.0 LANGUAGES CXX)

# Release at -O3 with OpenMP is the product's speed contract; other builds are for debugging.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
option(GOMBF_NATIVE "Tune for this CPU (-march=native)" OFF)
option(GOMBF_BUILD_TESTS "Build tests" ON)
option(GOMBF_BUILD_BENCHMARKS "Build Google Benchmark targets" ON)
option(GOMBF_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(GOMBF_BUILD_PYTHON "Build the gombf Python module (pybind11; src/python)" ON)

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio highgui objdetect calib3d)
find_package(dlib REQUIRED)
find_package(OpenMP REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
pkg_check_modules(LZMA REQUIRED IMPORTED_TARGET liblzma)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)

set(GOMBF_WARNINGS -Wall -Wextra -Wno-sign-compare -Wno-unused-parameter)

# Fuzzing builds (see the GOMBF_BUILD_FUZZERS block at the end and scripts/fuzz.sh): every library is
# compiled with coverage instrumentation and AddressSanitizer, so libFuzzer sees inside the decoders.
if(GOMBF_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GOMBF_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # UndefinedBehaviorSanitizer too, every finding fatal, so libFuzzer stops at it like at a crash.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (scripts/sanitize.sh, own build dir):
# every library, test and the CLI instrumented; any UB finding aborts the test that hit it.
option(GOMBF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(GOMBF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# One library, one folder per layer (see ARCHITECTURE.md). Each layer is a static component that links
# only the layers below it, so the build enforces that dependencies point one way; gombf::gombf is the
# single public target over all of them. Sources are picked up by glob (adding a file needs no edit
# here); *_test.cc and *_bench.cc are excluded.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()
configure_file(src/gombf/core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/gombf/core/version.h @ONLY)
set(GOMBF_LAYERS core geometry io model projection render fitting synthesis regression tracking evaluation)

# The libraries each layer uses, read from its files' includes (ARCHITECTURE.md has the same table):
# PUBLIC when a header of the layer includes the library (or, for OpenMP, see below), PRIVATE when only
# its .cc files do, TESTS for what only the layer's *_test.cc add. A layer also gets what the layers below
# it link PUBLIC. OpenCV is linked per module. OpenMP is PUBLIC from core: core's headers expose Eigen,
# whose headers compile differently with -fopenmp (parallel matrix products), so every file that includes
# Eigen must see the same flag; the other layers that use OpenMP list it PRIVATE too. LBFGS++ (fitting)
# is header-only and has no target. Every layer needs a row here; core/layering_test.cc fails when a row
# differs from what the layer's files include.
macro(gombf_layer_libraries layer)
  cmake_parse_arguments(GOMBF_ROW "" "" "PUBLIC;PRIVATE;TESTS" ${ARGN})
  set(GOMBF_PUBLIC_LIBS_${layer} ${GOMBF_ROW_PUBLIC})
  set(GOMBF_PRIVATE_LIBS_${layer} ${GOMBF_ROW_PRIVATE})
  set(GOMBF_TEST_LIBS_${layer} ${GOMBF_ROW_TESTS})
  set(GOMBF_HAS_LIBRARY_ROW_${layer} ON)
endmacro()
gombf_layer_libraries(core       PUBLIC Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX
                                 PRIVATE spdlog::spdlog PkgConfig::DEFLATE)
gombf_layer_libraries(geometry   PUBLIC Eigen3::Eigen opencv_core
                                 PRIVATE opencv_imgproc opencv_calib3d)
gombf_layer_libraries(io         PUBLIC Eigen3::Eigen opencv_core
                                 PRIVATE fmt::fmt opencv_imgproc opencv_imgcodecs opencv_videoio PkgConfig::MATIO
                                         ZLIB::ZLIB)
gombf_layer_libraries(model      PUBLIC Eigen3::Eigen
                                 PRIVATE fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
                                         PkgConfig::LZMA)
gombf_layer_libraries(projection PUBLIC Eigen3::Eigen)
gombf_layer_libraries(render     PUBLIC Eigen3::Eigen opencv_core
                                 PRIVATE opencv_imgproc opencv_imgcodecs OpenMP::OpenMP_CXX)
gombf_layer_libraries(fitting    PUBLIC Eigen3::Eigen opencv_core opencv_objdetect dlib::dlib
                                 PRIVATE fmt::fmt spdlog::spdlog opencv_imgproc opencv_calib3d OpenMP::OpenMP_CXX)
gombf_layer_libraries(synthesis  PUBLIC Eigen3::Eigen opencv_core
                                 PRIVATE fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json opencv_imgproc
                                         opencv_videoio OpenMP::OpenMP_CXX)
gombf_layer_libraries(regression PUBLIC Eigen3::Eigen opencv_core
                                 PRIVATE fmt::fmt spdlog::spdlog opencv_imgproc opencv_imgcodecs OpenMP::OpenMP_CXX)
gombf_layer_libraries(tracking   PUBLIC Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
                                 PRIVATE fmt::fmt spdlog::spdlog opencv_imgproc opencv_videoio opencv_highgui
                                 TESTS opencv_imgcodecs)
gombf_layer_libraries(evaluation PUBLIC Eigen3::Eigen
                                 PRIVATE fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json)

set(GOMBF_LAYERS_BELOW)
set(GOMBF_COMPONENTS)
foreach(layer ${GOMBF_LAYERS})
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/gombf/${layer}/*.cc
                                            ${CMAKE_CURRENT_SOURCE_DIR}/src/gombf/${layer}/detail/*.cc)
  list(FILTER layer_sources EXCLUDE REGEX "_(test|bench)\\.cc$")
  if(NOT layer_sources)
    continue()
  endif()
  add_library(gombf_${layer} STATIC ${layer_sources})
  target_include_directories(gombf_${layer} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(gombf_${layer} PRIVATE ${GOMBF_WARNINGS})
  # Private: tuning the library for this CPU must not leak into the programs that link it.
  if(GOMBF_NATIVE)
    target_compile_options(gombf_${layer} PRIVATE -march=native)
  endif()
  if(NOT GOMBF_HAS_LIBRARY_ROW_${layer})
    message(FATAL_ERROR "layer ${layer} has no gombf_layer_libraries(...) row in CMakeLists.txt")
  endif()
  target_link_libraries(gombf_${layer}
    PUBLIC ${GOMBF_LAYERS_BELOW} ${GOMBF_PUBLIC_LIBS_${layer}}
    PRIVATE ${GOMBF_PRIVATE_LIBS_${layer}})
  set_target_properties(gombf_${layer} PROPERTIES EXPORT_NAME ${layer})
  list(APPEND GOMBF_LAYERS_BELOW gombf_${layer})
  list(APPEND GOMBF_COMPONENTS gombf_${layer})
endforeach()

add_library(gombf INTERFACE)
add_library(gombf::gombf ALIAS gombf)
target_link_libraries(gombf INTERFACE ${GOMBF_COMPONENTS})

# The CLI: every src/cli/*.cc registers its subcommands itself (see src/cli/command_registry.h).
file(GLOB GOMBF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cc)
list(FILTER GOMBF_CLI_SOURCES EXCLUDE REGEX "_test\\.cc$")
add_executable(gombf_cli ${GOMBF_CLI_SOURCES})
set_target_properties(gombf_cli PROPERTIES OUTPUT_NAME gombf)
target_compile_options(gombf_cli PRIVATE ${GOMBF_WARNINGS})
# What src/cli/*.cc include themselves (also the CLI tests').
set(GOMBF_CLI_LIBS CLI11::CLI11 fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX opencv_core
                   opencv_imgproc opencv_imgcodecs opencv_videoio)
target_link_libraries(gombf_cli PRIVATE gombf ${GOMBF_CLI_LIBS})

# Test scaffolding (tests/testing/: stand-in face models, procedural faces and videos, a tiny tracker
# trained in seconds): one library for the tests, benchmarks and fuzzers, never part of gombf::gombf and
# never installed.
if(GOMBF_BUILD_TESTS OR GOMBF_BUILD_BENCHMARKS OR GOMBF_BUILD_FUZZERS)
  file(GLOB GOMBF_TESTING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/testing/*.cc)
  add_library(gombf_testing STATIC ${GOMBF_TESTING_SOURCES})
  target_include_directories(gombf_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_compile_options(gombf_testing PRIVATE ${GOMBF_WARNINGS})
  target_link_libraries(gombf_testing PUBLIC gombf opencv_core PRIVATE opencv_imgproc opencv_imgcodecs)
endif()

if(GOMBF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test binary per layer, from the co-located *_test.cc files. Layers from `model` up also get
  # tests/model_fixture.cc (the shared ICT model, imported once).
  set(with_model_fixture OFF)
  # The layer order for core/layering_test.cc, which checks it against ARCHITECTURE.md.
  string(REPLACE ";" "," GOMBF_LAYER_ORDER "${GOMBF_LAYERS}")
  foreach(layer ${GOMBF_LAYERS})
    if(layer STREQUAL "model")
      set(with_model_fixture ON)
    endif()
    file(GLOB layer_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/gombf/${layer}/*_test.cc)
    if(layer_tests)
      set(support ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_support.cc)
      if(with_model_fixture)
        list(APPEND support ${CMAKE_CURRENT_SOURCE_DIR}/tests/model_fixture.cc)
      endif()
      add_executable(gombf_${layer}_test ${layer_tests} ${support})
      target_include_directories(gombf_${layer}_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
      # A layer's tests see its internals: they get its private libraries too.
      target_link_libraries(gombf_${layer}_test PRIVATE gombf_${layer} gombf_testing GTest::gtest GTest::gtest_main
                            ${GOMBF_PRIVATE_LIBS_${layer}} ${GOMBF_TEST_LIBS_${layer}})
      target_compile_definitions(gombf_${layer}_test PRIVATE
        GOMBF_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}" GOMBF_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
        GOMBF_LAYER_ORDER="${GOMBF_LAYER_ORDER}")
      gtest_discover_tests(gombf_${layer}_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer})
    endif()
  endforeach()
  file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*_test.cc)
  if(cli_tests)
    add_executable(gombf_cli_test ${cli_tests} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_support.cc
                                  ${CMAKE_CURRENT_SOURCE_DIR}/tests/model_fixture.cc)
    target_include_directories(gombf_cli_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_link_libraries(gombf_cli_test PRIVATE gombf gombf_testing GTest::gtest GTest::gtest_main ${GOMBF_CLI_LIBS})
    target_compile_definitions(gombf_cli_test PRIVATE
      GOMBF_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}" GOMBF_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
      GOMBF_CLI="$<TARGET_FILE:gombf_cli>")
    add_dependencies(gombf_cli_test gombf_cli)
    gtest_discover_tests(gombf_cli_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
  endif()
  # The vector kernels pick the widest instruction set at run time; run the layers that have kernels
  # again capped to AVX2 and to baseline x86-64, so every level's code is tested on this machine.
  foreach(level baseline avx2)
    foreach(layer core regression)
      add_test(NAME ${layer}_tests_simd_${level} COMMAND gombf_${layer}_test)
      set_tests_properties(${layer}_tests_simd_${level} PROPERTIES ENVIRONMENT GOMBF_SIMD=${level} LABELS ${layer})
    endforeach()
  endforeach()
  # Installed-package consumer test: install into the build tree and build a program with find_package(gombf).
  add_test(NAME install_find_package
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_CURRENT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_consumer/run.cmake)
  set_tests_properties(install_find_package PROPERTIES LABELS install TIMEOUT 600)
  # The layout of every C++ file follows .clang-format (skipped, exit 77, where clang-format is missing).
  add_test(NAME clang_format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/format.sh --check)
  set_tests_properties(clang_format PROPERTIES LABELS style SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

if(GOMBF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/gombf/*/*_bench.cc)
  if(bench_sources)
    add_executable(gombf_bench ${bench_sources})
    target_include_directories(gombf_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_link_libraries(gombf_bench PRIVATE gombf gombf_testing benchmark::benchmark benchmark::benchmark_main)
  endif()
endif()

# Not in sanitizer or fuzzer builds: an instrumented module cannot be loaded by an uninstrumented python3.
if(GOMBF_BUILD_PYTHON AND NOT GOMBF_SANITIZE AND NOT GOMBF_BUILD_FUZZERS)
  add_subdirectory(src/python)
endif()

if(GOMBF_BUILD_FUZZERS)
  # One libFuzzer executable per fuzz/<name>_fuzz.cc. Each links only the layers it includes
  # ("gombf/<layer>/..."), so building a fuzzer does not build the whole toolkit.
  file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzz.cc)
  foreach(src ${fuzz_sources})
    get_filename_component(name ${src} NAME_WE)
    file(STRINGS ${src} fuzz_includes REGEX "^#include \"gombf/[a-z]+/")
    set(fuzz_layers)
    foreach(line ${fuzz_includes})
      string(REGEX REPLACE "^#include \"gombf/([a-z]+)/.*" "\\1" layer "${line}")
      if(TARGET gombf_${layer})
        list(APPEND fuzz_layers gombf_${layer})
      endif()
    endforeach()
    list(REMOVE_DUPLICATES fuzz_layers)
    if(NOT fuzz_layers)
      set(fuzz_layers gombf)
    endif()
    file(STRINGS ${src} testing_includes REGEX "^#include \"testing/")
    if(testing_includes)
      list(APPEND fuzz_layers gombf_testing)
    endif()
    # A library the fuzzer includes itself that its layers link privately (io: matio).
    file(STRINGS ${src} matio_includes REGEX "^#include <matio\\.h>")
    if(matio_includes)
      list(APPEND fuzz_layers PkgConfig::MATIO)
    endif()
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE ${fuzz_layers})
    list(APPEND GOMBF_FUZZ_TARGETS ${name})
  endforeach()
  add_custom_target(gombf_fuzzers DEPENDS ${GOMBF_FUZZ_TARGETS})
endif()

install(TARGETS gombf ${GOMBF_COMPONENTS} gombf_cli EXPORT gombfTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/gombf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/gombf/core/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gombf/core)
install(EXPORT gombfTargets NAMESPACE gombf:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gombf)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/gombfConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/gombfConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gombf)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gombfConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gombfConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/gombfConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gombf)
