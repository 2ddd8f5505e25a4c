#include "fuzz/entry_points.hpp"

namespace lipmotion::fuzz {
namespace {

constexpr Target kTargets[] = {
    {"track", fuzz_track},
    {"lab", fuzz_lab},
    {"textgrid", fuzz_textgrid},
    {"alignment_json", fuzz_alignment_json},
    {"grid_align", fuzz_grid_align},
    {"htk_features", fuzz_htk_features},
    {"htk_config", fuzz_htk_config},
    {"dynamics_model", fuzz_dynamics_model},
    {"face_model", fuzz_face_model},
    {"aligner_model", fuzz_aligner_model},
    {"stream", fuzz_stream},
    {"head_motion", fuzz_head_motion},
    {"blinks", fuzz_blinks},
    {"face_mouth", fuzz_face_mouth},
    {"landmarks", fuzz_landmarks},
    {"eyes", fuzz_eyes},
    {"survey_request", fuzz_survey_request},
};

}  // namespace

std::span<const Target> targets() { return kTargets; }

const Target* find_target(std::string_view name) {
  for (const Target& target : kTargets)
    if (target.name == name) return &target;
  return nullptr;
}

}  // namespace lipmotion::fuzz
