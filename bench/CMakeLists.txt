find_package(benchmark REQUIRED)

# vservo_add_bench(<name> <sources...>): one Google Benchmark program.
function(vservo_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vservo::vservo benchmark::benchmark)
endfunction()

vservo_add_bench(bench_planning bench_planning.cpp)
vservo_add_bench(bench_vision bench_vision.cpp)
