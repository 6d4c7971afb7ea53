# Per-target settings, applied with cavemap_target_defaults(<target>): warnings (errors when
# CAVEMAP_WERROR), the sanitizer chosen by CAVEMAP_SANITIZE, and fuzzer coverage instrumentation
# when CAVEMAP_BUILD_FUZZERS. Nothing is set globally: a target that does not call this gets
# the compiler's defaults, so third-party code is never built with our flag set.

set(cavemap_warning_flags
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wold-style-cast
  -Wnon-virtual-dtor -Woverloaded-virtual -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough -Wcast-qual)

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
  if(CAVEMAP_BUILD_FUZZERS)
    # Coverage instrumentation for every library the fuzz targets link; the targets
    # themselves add -fsanitize=fuzzer (cavemap_add_fuzzer).
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

function(cavemap_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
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
