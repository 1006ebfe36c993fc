cmake_minimum_required(VERSION 3.22)
project(motiondb VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Binaries run on any CPU of their architecture: no -march or -mavx2 here.
# The hot index kernels carry an AVX2 copy that is chosen at run time
# (core/base/simd.h; MOTIONDB_SIMD=portable in the environment forces the
# baseline copy). OFF leaves the AVX2 copies out.
option(MOTIONDB_AVX2 "Build run-time dispatched AVX2 kernels (x86-64)" ON)
if(NOT MOTIONDB_AVX2)
  add_compile_definitions(MOTIONDB_NO_AVX2)
endif()
# Opt-in for a build that only runs where it was built: Eigen's fit kernels
# then use the build host's vector units too (about 1.5x faster fits with
# AVX2 + FMA, bench/README.md). Never the default: packages must be portable.
# On AVX-512 hosts GCC 12's own intrinsic headers warn (-Wmaybe-uninitialized)
# inside Eigen, so this is for plain builds, not with MOTIONDB_WERROR.
option(MOTIONDB_NATIVE "Compile for the build host's CPU (-march=native)" OFF)
if(MOTIONDB_NATIVE)
  add_compile_options(-march=native)
endif()

option(MOTIONDB_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
option(MOTIONDB_TSAN "Build with ThreadSanitizer" OFF)
option(MOTIONDB_BUILD_TESTS "Build the test suite" ON)
option(MOTIONDB_BUILD_BENCH "Build benchmarks" ON)
# Sanitizer builds (scripts/sanitize.sh runs them in CI). UBSan does not
# recover: the first undefined-behaviour report aborts the test.
if(MOTIONDB_SANITIZE AND MOTIONDB_TSAN)
  message(FATAL_ERROR "MOTIONDB_SANITIZE and MOTIONDB_TSAN are exclusive")
endif()
if(MOTIONDB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(MOTIONDB_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED CONFIG)
find_package(SQLite3 REQUIRED)
find_package(flann REQUIRED CONFIG)
find_package(Protobuf REQUIRED)
find_package(gRPC REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# Debian's cpp-httplib is a compiled library; its .pc file carries the
# feature defines its ABI was built with.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(OpenSSL REQUIRED)

# Warnings on our own code only (not on generated protobuf code). They are
# errors in dev and CI builds (scripts/build.sh turns this on), not in a
# user's plain build, where a newer compiler may warn about new things.
option(MOTIONDB_WERROR "Treat compiler warnings as errors" OFF)
set(MOTIONDB_WARNINGS -Wall -Wextra)
if(MOTIONDB_WERROR)
  list(APPEND MOTIONDB_WARNINGS -Werror)
endif()

# Sources of a layer: every .cc in the folder except tests, fuzzers, mains.
function(motiondb_sources out dir)
  file(GLOB all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cc)
  list(FILTER all EXCLUDE REGEX "(_test|_fuzz|_main)\\.cc$")
  set(${out} ${all} PARENT_SCOPE)
endfunction()

# --- core: formats and math, no network -----------------------------------
# base: Motion, Status, body frame, slicing. io: readers and writers.
# model: the network fit and segmentation. features: retrieval features.
# synth: the synthetic BVH generator. Each library links only what it may use;
# cmake/check_layers.cmake also fails the build on an include that goes up.
function(motiondb_core_library name dir)
  motiondb_sources(srcs core/${dir})
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARGN})
  target_compile_options(${name} PRIVATE ${MOTIONDB_WARNINGS})
endfunction()
motiondb_core_library(motiondb_base base Eigen3::Eigen Threads::Threads)
motiondb_core_library(motiondb_io io motiondb_base OpenSSL::Crypto)
motiondb_core_library(motiondb_model model motiondb_base)
motiondb_core_library(motiondb_features features motiondb_model motiondb_base)
motiondb_core_library(motiondb_synth synth motiondb_base)
add_library(motiondb_core INTERFACE)
target_link_libraries(motiondb_core INTERFACE motiondb_io motiondb_model
  motiondb_features motiondb_synth)

# Include-direction check over every layer's sources, rerun when one changes.
file(GLOB_RECURSE MOTIONDB_LAYERED_SRCS CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/core/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/index/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/index/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/server/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/server/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/clients/cli/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/clients/cli/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.h)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/layers.ok
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DSTAMP=${CMAKE_CURRENT_BINARY_DIR}/layers.ok
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_layers.cmake
  DEPENDS ${MOTIONDB_LAYERED_SRCS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking that no include goes up a layer")
add_custom_target(motiondb_layers ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/layers.ok)
foreach(lib motiondb_base motiondb_io motiondb_model motiondb_features motiondb_synth)
  add_dependencies(${lib} motiondb_layers)
endforeach()

# --- index: SQLite catalog + FLANN k-NN ------------------------------------
motiondb_sources(INDEX_SRCS index)
add_library(motiondb_index STATIC ${INDEX_SRCS} ${CMAKE_CURRENT_SOURCE_DIR}/index/catalog.h)
target_link_libraries(motiondb_index PUBLIC motiondb_io motiondb_model
  motiondb_features SQLite::SQLite3 flann::flann_cpp
  PRIVATE PkgConfig::LZ4)
target_compile_options(motiondb_index PRIVATE ${MOTIONDB_WARNINGS})

# --- proto: generated gRPC/protobuf code -----------------------------------
set(PROTO_SRC ${CMAKE_CURRENT_SOURCE_DIR}/proto/motiondb.proto)
set(PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${PROTO_OUT})
get_target_property(GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
add_custom_command(
  OUTPUT ${PROTO_OUT}/motiondb.pb.cc ${PROTO_OUT}/motiondb.pb.h
         ${PROTO_OUT}/motiondb.grpc.pb.cc ${PROTO_OUT}/motiondb.grpc.pb.h
  COMMAND protobuf::protoc
  ARGS --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/proto
       --cpp_out=${PROTO_OUT} --grpc_out=${PROTO_OUT}
       --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
       ${PROTO_SRC}
  DEPENDS ${PROTO_SRC})
add_library(motiondb_proto STATIC
  ${PROTO_OUT}/motiondb.pb.cc ${PROTO_OUT}/motiondb.grpc.pb.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/proto/grpc_code_name.cc)
target_include_directories(motiondb_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(motiondb_proto SYSTEM PUBLIC ${PROTO_OUT})
target_link_libraries(motiondb_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# --- server: gRPC glue over index ------------------------------------------
motiondb_sources(SERVER_SRCS server)
add_library(motiondb_service STATIC ${SERVER_SRCS} ${PROTO_OUT}/motiondb.pb.h)
target_link_libraries(motiondb_service PUBLIC motiondb_index motiondb_proto
  gRPC::grpc++ gRPC::grpc++_reflection PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_options(motiondb_service PRIVATE ${MOTIONDB_WARNINGS})
# The browser viewer's files (viewer/) and three.js from Debian's libjs-three,
# copied into one folder beside the server binary (its default --http-root).
set(MOTIONDB_THREE_JS /usr/share/javascript/three/three.min.js CACHE FILEPATH
  "three.min.js (Debian libjs-three) served with the viewer")
file(GLOB VIEWER_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.html
  ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.js ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.css)
set(VIEWER_OUT ${CMAKE_CURRENT_BINARY_DIR}/viewer)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer.stamp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VIEWER_OUT}
  COMMAND ${CMAKE_COMMAND} -E copy ${VIEWER_FILES} ${VIEWER_OUT}/
  COMMAND ${CMAKE_COMMAND} -E copy ${MOTIONDB_THREE_JS} ${VIEWER_OUT}/three.min.js
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/viewer.stamp
  DEPENDS ${VIEWER_FILES} ${MOTIONDB_THREE_JS}
  COMMENT "Copying the viewer and three.js to ${VIEWER_OUT}")
add_custom_target(motiondb_viewer ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/viewer.stamp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/server_main.cc)
  add_executable(motiondb-server server/server_main.cc)
  target_link_libraries(motiondb-server PRIVATE motiondb_service absl::synchronization
    CLI11::CLI11)
  target_compile_options(motiondb-server PRIVATE ${MOTIONDB_WARNINGS})
  add_dependencies(motiondb-server motiondb_viewer)
endif()

# --- clients: the motiondb CLI ---------------------------------------------
motiondb_sources(CLI_SRCS clients/cli)
add_library(motiondb_cli STATIC ${CLI_SRCS} ${PROTO_OUT}/motiondb.pb.h)
target_link_libraries(motiondb_cli PUBLIC motiondb_io motiondb_model motiondb_features
  motiondb_synth motiondb_proto gRPC::grpc++ nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_options(motiondb_cli PRIVATE ${MOTIONDB_WARNINGS})
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/clients/cli/motiondb_main.cc)
  add_executable(motiondb clients/cli/motiondb_main.cc)
  target_link_libraries(motiondb PRIVATE motiondb_cli)
  target_compile_options(motiondb PRIVATE ${MOTIONDB_WARNINGS})
endif()

# --- tests -----------------------------------------------------------------
if(MOTIONDB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test binary per layer; tests sit beside the code they test.
  function(motiondb_test_binary name dir)
    file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
    if(srcs)
      add_executable(${name} ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_util.cc)
      # test_util.cc reads files (io) and makes synthetic ones (synth).
      target_link_libraries(${name} PRIVATE ${ARGN} motiondb_core GTest::gtest GTest::gtest_main)
      target_compile_options(${name} PRIVATE ${MOTIONDB_WARNINGS})
      target_compile_definitions(${name} PRIVATE
        MOTIONDB_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
        MOTIONDB_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
      gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
        PROPERTIES ENVIRONMENT "MOTIONDB_BINARY_DIR=${CMAKE_CURRENT_BINARY_DIR}")
    endif()
  endfunction()
  foreach(dir base io model features synth)
    motiondb_test_binary(core_${dir}_tests core/${dir} motiondb_core)
  endforeach()
  motiondb_test_binary(index_tests index motiondb_index)
  # The index tests again with the baseline kernels forced (core/base/simd.h),
  # so a run on an AVX2 machine checks both copies against brute force.
  gtest_discover_tests(index_tests TEST_PREFIX "portable." DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT
      "MOTIONDB_BINARY_DIR=${CMAKE_CURRENT_BINARY_DIR};MOTIONDB_SIMD=portable")
  motiondb_test_binary(server_tests server motiondb_service)
  motiondb_test_binary(cli_tests clients/cli motiondb_cli)
  motiondb_test_binary(integration_tests tests motiondb_service motiondb_cli)
  # A deliberate race in a gRPC handler, for the TSan build only:
  # scripts/sanitize.sh fails unless TSan reports it under tsan.supp.
  # tsan_report_filter.cc extends tsan.supp's race_top rule past inline
  # standard-library frames; it runs in TSan's report path, uninstrumented.
  if(MOTIONDB_TSAN)
    add_executable(tsan_race_canary tests/tsan_race_canary.cc)
    target_link_libraries(tsan_race_canary PRIVATE motiondb_proto gRPC::grpc++)
    target_compile_options(tsan_race_canary PRIVATE ${MOTIONDB_WARNINGS})
    set_source_files_properties(tests/tsan_report_filter.cc PROPERTIES
      COMPILE_OPTIONS "-fno-sanitize=thread")
    foreach(binary tsan_race_canary server_tests index_tests)
      target_sources(${binary} PRIVATE tests/tsan_report_filter.cc)
    endforeach()
  endif()
  set(MOTIONDB_PYTHON3 /usr/bin/python3 CACHE FILEPATH "python3 with grpcio and numpy")
  # Size limits of non-test sources: files <= 600 lines, functions <= 80.
  add_test(NAME code_size COMMAND ${MOTIONDB_PYTHON3}
    ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_size.py ${CMAKE_CURRENT_SOURCE_DIR})
  # The Python client package, pip-installed into a venv the way clients/README
  # says (offline: Debian's grpcio/protobuf/numpy/setuptools), then tested
  # against the real server (tests/python_client_test.py; exit 77 = skipped:
  # no data outside CI).
  set(PY_VENV ${CMAKE_CURRENT_BINARY_DIR}/python-venv)
  if(EXISTS ${MOTIONDB_PYTHON3})
    add_test(NAME python_client_install
      COMMAND sh -c "rm -rf '${PY_VENV}' && '${MOTIONDB_PYTHON3}' -m venv --system-site-packages '${PY_VENV}' && '${PY_VENV}/bin/pip' install --quiet --no-build-isolation '${CMAKE_CURRENT_SOURCE_DIR}/clients/python'")
    set_tests_properties(python_client_install PROPERTIES
      FIXTURES_SETUP python_client TIMEOUT 300)
    add_test(NAME python_client_test
      COMMAND ${PY_VENV}/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/tests/python_client_test.py)
    set_tests_properties(python_client_test PROPERTIES
      FIXTURES_REQUIRED python_client SKIP_RETURN_CODE 77 TIMEOUT 300
      ENVIRONMENT "MOTIONDB_BINARY_DIR=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
    # The browser viewer in headless Chromium (tests/viewer_test.py; exit 77 =
    # skipped: no chromium outside CI). Screenshots go to test-artifacts/.
    add_test(NAME viewer_test
      COMMAND ${MOTIONDB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tests/viewer_test.py)
    set_tests_properties(viewer_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
      ENVIRONMENT "MOTIONDB_BINARY_DIR=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()

# --- benchmarks (print tables; not tests) ----------------------------------
if(MOTIONDB_BUILD_BENCH)
  file(GLOB BENCH_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
  foreach(src ${BENCH_SRCS})
    get_filename_component(bname ${src} NAME_WE)
    add_executable(${bname} ${src})
    target_link_libraries(${bname} PRIVATE motiondb_index motiondb_core CLI11::CLI11)
    target_compile_options(${bname} PRIVATE ${MOTIONDB_WARNINGS})
  endforeach()
  if(TARGET retrieval_bench)
    target_sources(retrieval_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench/retrieval_baselines.cc)
  endif()
  # The load run is a gRPC client of the real server binary; its helpers
  # are named load_*.cc so the glob above does not make them executables.
  if(TARGET load_bench)
    target_sources(load_bench PRIVATE
      ${CMAKE_CURRENT_SOURCE_DIR}/bench/load_clients.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/bench/load_setup.cc)
    target_link_libraries(load_bench PRIVATE motiondb_proto gRPC::grpc++ absl::synchronization)
    if(TARGET motiondb-server)
      add_dependencies(load_bench motiondb-server)
    endif()
  endif()
  # Bulk ingest through the real server and CLI (bench/ingest_bench.cc).
  if(TARGET ingest_bench)
    target_sources(ingest_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench/load_setup.cc)
    if(TARGET motiondb-server AND TARGET motiondb)
      add_dependencies(ingest_bench motiondb-server motiondb)
    endif()
  endif()
endif()
