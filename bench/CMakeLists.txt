# Google Benchmark targets, one per stage (bench_<stage>.cpp); run them as build/bench/bench_<stage>.
find_package(benchmark REQUIRED)
file(GLOB LIPMOTION_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source IN LISTS LIPMOTION_BENCH_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "^bench_" "" stage ${name})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE lipmotion_${stage} benchmark::benchmark_main)
endforeach()
# bench_audio's power_spectrum_512* compare RealFft's FFTW plan with a timed one and check both
# against FFTW in double precision.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3 fftw3f)
target_link_libraries(bench_audio PRIVATE PkgConfig::FFTW3)
