# The fuzzed entry points, one library per stage they read for (so that a fuzz program links only
# its stage), the registry of them all that the suite's replay of kept inputs links (tests/fuzz/),
# and with LIPMOTION_FUZZ one libFuzzer program per entry point (scripts/fuzz runs them).
add_library(lipmotion_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(lipmotion_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lipmotion_fuzz_support PUBLIC lipmotion_core)

add_library(lipmotion_fuzz_text STATIC text_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_text PUBLIC lipmotion_fuzz_support lipmotion_track lipmotion_phonetics)
add_library(lipmotion_fuzz_audio STATIC audio_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_audio PUBLIC lipmotion_fuzz_support lipmotion_audio)
add_library(lipmotion_fuzz_dynamics STATIC dynamics_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_dynamics PUBLIC lipmotion_fuzz_support lipmotion_dynamics)
target_compile_definitions(lipmotion_fuzz_dynamics PRIVATE LIPMOTION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_library(lipmotion_fuzz_face STATIC face_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_face PUBLIC lipmotion_fuzz_support lipmotion_face)
add_library(lipmotion_fuzz_align STATIC align_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_align PUBLIC lipmotion_fuzz_support lipmotion_align)

add_library(lipmotion_fuzz_export STATIC export_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_export PUBLIC lipmotion_fuzz_support lipmotion_export)
add_library(lipmotion_fuzz_speaker STATIC speaker_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_speaker PUBLIC lipmotion_fuzz_support lipmotion_speaker)
add_library(lipmotion_fuzz_survey STATIC survey_entry_points.cpp)
target_link_libraries(lipmotion_fuzz_survey PUBLIC lipmotion_fuzz_support lipmotion_survey lipmotion_web)

add_library(lipmotion_fuzz_entry_points STATIC entry_points.cpp)
target_link_libraries(lipmotion_fuzz_entry_points PUBLIC lipmotion_fuzz_text lipmotion_fuzz_audio lipmotion_fuzz_dynamics
  lipmotion_fuzz_face lipmotion_fuzz_align lipmotion_fuzz_export lipmotion_fuzz_speaker lipmotion_fuzz_survey)

if(LIPMOTION_FUZZ)
  set(LIPMOTION_FUZZ_TARGETS
    track:text lab:text textgrid:text alignment_json:text grid_align:text htk_features:audio htk_config:audio
    dynamics_model:dynamics stream:dynamics face_model:face head_motion:face blinks:face aligner_model:align
    face_mouth:export landmarks:speaker eyes:speaker survey_request:survey)
  foreach(entry IN LISTS LIPMOTION_FUZZ_TARGETS)
    string(REPLACE ":" ";" parts ${entry})
    list(GET parts 0 target)
    list(GET parts 1 library)
    add_executable(fuzz_${target} fuzz_target.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE LIPMOTION_FUZZ_ENTRY=fuzz_${target})
    target_link_libraries(fuzz_${target} PRIVATE lipmotion_fuzz_${library})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
