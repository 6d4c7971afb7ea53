# Per-target settings, applied with cavemap_target_defaults(<target>): warnings (errors when
# CAVEMAP_WERROR), the sanitizer chosen by CAVEMAP_SANITIZE, and fuzzer coverage instrumentation
# when CAVEMAP_BUILD_FUZZERS. Nothing is set globally: a target that does not call this gets
# the compiler's defaults, so third-party code is never built with our flag set.

set(cavemap_warning_flags
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wold-style-cast
  -Wnon-virtual-dtor -Woverloaded-virtual -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough -Wcast-qual)

# The libraries tests/fuzz's targets link (cavemap_add_fuzzer LIBS, and what those link).
set(CAVEMAP_FUZZED_LIBRARIES cavemap_protocol cavemap_drivers cavemap_mapping cavemap_daemon
  cavemap_viewer)

function(cavemap_sanitize target)
  if(CAVEMAP_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${CAVEMAP_SANITIZE}
      -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=${CAVEMAP_SANITIZE})
    if(CAVEMAP_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # GCC 12 warns (-Wtsan) that TSan does not model std::atomic_thread_fence, which Asio's
      # handlers use; with -Werror no target that includes Asio would build under TSan.
      target_compile_options(${target} PRIVATE -Wno-tsan)
    endif()
  endif()
  if(CAVEMAP_BUILD_FUZZERS AND target IN_LIST CAVEMAP_FUZZED_LIBRARIES)
    # Coverage instrumentation for the libraries the fuzz targets link, and nothing else: the
    # targets themselves add -fsanitize=fuzzer (cavemap_add_fuzzer); the tests, the simulators
    # and the tools gain nothing from it but a slower build.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# Debug information in the Debug and RelWithDebInfo builds. -g1 (clang: line tables only) keeps
# what backtraces, sanitizer reports, perf and core dumps need (function names, files, lines)
# and drops the variables' descriptions: it cuts compile time by about a quarter (measured on
# the heaviest files: 19.4 s -> 16.4 s, 21.5 s -> 14.2 s, 24.8 s -> 14.9 s with g++ 12 -O2), and
# the three builds of CI are mostly compile time. Set CAVEMAP_DEBUG_INFO=-g for a debugger's
# view of local variables.
set(CAVEMAP_DEBUG_INFO "-g1" CACHE STRING "debug information flag for Debug and RelWithDebInfo")

# Unity (jumbo) build: each target's sources are compiled in batches, one translation unit per
# batch, so the headers every file includes (Asio, spdlog, fmt, json, gtest) are parsed and their
# templates instantiated once per batch instead of once per file. The build is mostly that work
# (docs/testing.md, "CI and its time"). For quick incremental edits, where one changed file would
# recompile its whole batch, configure with -DCAVEMAP_UNITY_BUILD=OFF.
set(CAVEMAP_UNITY_BATCH_SIZE 16 CACHE STRING "sources per translation unit in the unity build")

function(cavemap_target_defaults target)
  if(CAVEMAP_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON
      UNITY_BUILD_BATCH_SIZE ${CAVEMAP_UNITY_BATCH_SIZE})
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # g++ takes every file but the one it compiles for a header, and warns when a class there
      # has a member of a type from an anonymous namespace (a pimpl's Impl holding the file's
      # private types): in a batch, every source but the first is such a "header".
      target_compile_options(${target} PRIVATE -Wno-subobject-linkage)
    endif()
  endif()
  target_compile_features(${target} PUBLIC cxx_std_20)
  # After CMake's own -g in the command line: the last -g level wins.
  target_compile_options(${target} PRIVATE
    $<$<CONFIG:Debug,RelWithDebInfo>:${CAVEMAP_DEBUG_INFO}>)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE ${cavemap_warning_flags})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Not -Wuseless-cast: a cast needed where size_t is 32 bits is "useless" on 64-bit builds.
    target_compile_options(${target} PRIVATE -Wduplicated-cond -Wlogical-op)
  endif()
  if(CAVEMAP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  cavemap_sanitize(${target})
endfunction()
