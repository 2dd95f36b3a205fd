# Micro-benchmarks (Google Benchmark).

find_package(benchmark REQUIRED)

add_executable(wetdem_bench_contact contact_bench.cpp)
target_link_libraries(wetdem_bench_contact PRIVATE benchmark::benchmark wetdem::wetdem wetdem_warnings)

# Timings are only meaningful with optimisation. Release is the default build
# type; for configurations without optimisation flags (Debug or an empty build
# type) still compile the benchmarks with -O2.
target_compile_options(wetdem_bench_contact PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU,Clang,AppleClang>,$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>>:-O2>)
