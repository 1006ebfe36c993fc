# Fails when a source includes a header from a layer above its own:
#   core/base <- core/io, core/model, core/synth <- core/features (model too)
#   <- index <- server; clients/cli uses core only; benches core and index;
#   proto/ (the wire API and its helpers) server, clients, benches and tests.
# Tests (*_test.cc, *_fuzz.cc, test-only *_test_*.h) may also use tests/,
# core/io and core/synth.
# Run as: cmake -DSOURCE_DIR=... -DSTAMP=... -P check_layers.cmake
cmake_policy(SET CMP0057 NEW)
set(core_all core/base core/io core/model core/features core/synth)
set(allowed_core/base "")
set(allowed_core/io core/base)
set(allowed_core/model core/base)
set(allowed_core/synth core/base)
set(allowed_core/features core/base core/model)
set(allowed_index ${core_all})
set(allowed_server ${core_all} index proto)
set(allowed_clients/cli ${core_all} proto)
set(allowed_bench ${core_all} index bench proto)
set(allowed_tests ${core_all} index server clients/cli bench tests proto)
set(test_extra tests core/io core/synth)

set(errors "")
foreach(layer core/base core/io core/model core/features core/synth index
              proto server clients/cli bench tests)
  file(GLOB files ${SOURCE_DIR}/${layer}/*.cc ${SOURCE_DIR}/${layer}/*.h)
  foreach(file ${files})
    set(allowed ${layer} ${allowed_${layer}})
    if(file MATCHES "_(test|fuzz)\\.cc$|_test_[a-z_]+\\.h$")
      list(APPEND allowed ${test_extra})
    endif()
    file(STRINGS ${file} includes REGEX "^#include \"[a-z_]+/")
    foreach(line ${includes})
      string(REGEX REPLACE "^#include \"(.*)/[^/]+\".*$" "\\1" dir "${line}")
      if(NOT dir IN_LIST allowed)
        file(RELATIVE_PATH rel ${SOURCE_DIR} ${file})
        string(APPEND errors "  ${rel}: ${line} (${layer} may use: ${allowed})\n")
      endif()
    endforeach()
  endforeach()
endforeach()
if(errors)
  message(FATAL_ERROR "layering: includes that go up a layer:\n${errors}")
endif()
file(WRITE ${STAMP} "ok\n")
