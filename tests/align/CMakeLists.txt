lipmotion_test(align_tests
  SOURCES aligner_test.cpp boundary_corrections_test.cpp boundary_refinement_test.cpp boundary_figure_test.cpp corpus_test.cpp decoder_test.cpp features_test.cpp hmm_algorithms_test.cpp acoustic_model_test.cpp trainer_test.cpp streaming_features_test.cpp streaming_viterbi_test.cpp
    streaming_recognizer_test.cpp allocation_count.cpp
  LIBS lipmotion_align)
# GCC 12 false positive: assigning a fixed-size Eigen::Vector2d to a VectorXd instantiates Eigen's
# AVX-512 8-double packet load on the 16-byte object in a branch that never runs for size 2, and
# -Warray-bounds fires on it (GCC 12's AVX-512 intrinsics warnings inside Eigen, cf. GCC bug
# 105593; fixed in GCC 13). Only these two files hit it; nothing else loses the warning.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  set_source_files_properties(hmm_algorithms_test.cpp acoustic_model_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
endif()
# allocation_count.cpp replaces operator new/delete with malloc/free to count allocations; GCC 12
# sees std::allocator's inlined sized delete reach free() for memory from operator new and warns
# (-Wmismatched-new-delete), although the replaced pair matches.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(allocation_count.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()
