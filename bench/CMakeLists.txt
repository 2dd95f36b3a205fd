# Micro-benchmarks (Google Benchmark).

find_package(benchmark REQUIRED)

add_executable(wetdem_bench_contact contact_bench.cpp)
target_link_libraries(wetdem_bench_contact PRIVATE benchmark::benchmark wetdem::wetdem wetdem_warnings)

# Timings are only meaningful with optimisation. Release is the default build
# type; for configurations without optimisation flags (Debug or an empty build
# type) still compile the benchmarks with -O2.
target_compile_options(wetdem_bench_contact PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU,Clang,AppleClang>,$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>>:-O2>)

# Liquid conservation over many bridge events in the shaken box (a plain program, not a
# Google Benchmark): prints `events=<n> relative_error=<x>` as its last line.
add_executable(wetdem_liquid_balance liquid_balance.cpp)
target_link_libraries(wetdem_liquid_balance PRIVATE wetdem::wetdem wetdem_warnings)
target_compile_options(wetdem_liquid_balance PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU,Clang,AppleClang>,$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>>:-O2>)

# The accuracy-cost map (docs/accuracy.md): errors against analytic references and the cost per
# simulated second, for each time step, scalar type and skin; CSV on stdout.
add_executable(wetdem_accuracy_map accuracy_map.cpp)
target_link_libraries(wetdem_accuracy_map PRIVATE wetdem::wetdem wetdem_warnings)
target_compile_options(wetdem_accuracy_map PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU,Clang,AppleClang>,$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>>:-O2>)

# The macroscopic row of the accuracy map: the small split-bottom wedge's mean bridge volume for
# each time step and open model choice against a t_c/400 run; CSV on stdout. Minutes.
add_executable(wetdem_wedge_accuracy wedge_accuracy.cpp)
target_link_libraries(wetdem_wedge_accuracy PRIVATE wetdem::wetdem wetdem_warnings)
target_compile_options(wetdem_wedge_accuracy PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU,Clang,AppleClang>,$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>>:-O2>)

# The side-by-side comparison with LAMMPS (bench/compare/run): writes the settled dry bed as a
# LAMMPS data file and input script and times the same steps in wetdem.
add_executable(wetdem_compare_bed compare/compare_bed.cpp)
target_link_libraries(wetdem_compare_bed PRIVATE wetdem::wetdem wetdem_warnings)
target_compile_options(wetdem_compare_bed PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU,Clang,AppleClang>,$<NOT:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>>>:-O2>)

# The A/B harness of scripts/ab (two wetdem trees in one process), here with this tree on both
# sides, so that every build checks that it still compiles; scripts/ab builds it against two.
foreach(side a b)
  add_library(wetdem_ab_${side} OBJECT ab/side.cpp)
  target_link_libraries(wetdem_ab_${side} PRIVATE wetdem::wetdem wetdem_warnings)
  target_include_directories(wetdem_ab_${side} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(wetdem_ab_${side} PRIVATE wetdem=wetdem_${side}
                             wetdem_bench=wetdem_bench_${side} AB_SUFFIX=_${side})
endforeach()
add_executable(wetdem_ab ab/ab.cpp $<TARGET_OBJECTS:wetdem_ab_a> $<TARGET_OBJECTS:wetdem_ab_b>)
target_link_libraries(wetdem_ab PRIVATE wetdem::wetdem wetdem_warnings)
