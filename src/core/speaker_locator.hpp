// Where every command finds the models it uses. A speaker is a folder holding one person's
// models: the aligner (aligner.hmm), the face model (face.aam) and the dynamics models
// (KIND.json), named in its speaker.json when it has one (docs/SPEAKERS.md), else by those
// conventional names. The one resolver, in this order:
//   1. the folder given (--speaker DIR);
//   2. the LIPMOTION_SPEAKER environment variable;
//   3. the installed default speaker, <prefix>/share/lipmotion/speakers/default, found from the
//      running executable's own path (<prefix>/bin/lipmotion);
//   4. the source tree's shipped speaker (models/grid_s1), for a build that was not installed.
// A model named as a file (--aligner, --aam, --model FILE) is taken as it is, whatever the speaker.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace lipmotion {

// adaptation_prior: the aligner a new voice's is MAP-adapted from (aligner_free.hmm: trained
// without the reference times and word HMMs that the speaker's own aligner leans on at the
// utterance's edges); a speaker without one offers its aligner.
enum class SpeakerModel { aligner, face, dynamics, adaptation_prior };

inline constexpr std::string_view kSpeakerEnvironmentVariable = "LIPMOTION_SPEAKER";
inline constexpr std::string_view kSpeakerManifest = "speaker.json";

// The speaker folder to use: `requested` when not empty, else the first of the places above that
// exists. Error naming the folder when `requested` (or LIPMOTION_SPEAKER) is not a speaker, or
// listing the places looked in when none is.
std::filesystem::path find_speaker(const std::filesystem::path& requested);

// The places tried after an explicit request and LIPMOTION_SPEAKER, in order (for messages and docs).
std::vector<std::filesystem::path> default_speaker_candidates();

// The shipped speaker (the installed default, else the source tree's), whatever LIPMOTION_SPEAKER
// says: the prior a new speaker's aligner is adapted from. Error when neither is there.
std::filesystem::path find_shipped_speaker();

// The file of `model` in the speaker folder `speaker_dir`: from its speaker.json's "models" when it
// has one, else the conventional name. `dynamics_kind` names the dynamics model (dpds, slds …);
// empty: the speaker's default dynamics model. Error naming the folder when the speaker has no such
// model.
std::filesystem::path speaker_model_file(const std::filesystem::path& speaker_dir, SpeakerModel model,
                                         std::string_view dynamics_kind = {});

// What a command loads: `given` when it names a file; for a dynamics model, `given` may instead be
// a kind name (`--model slds`), taken from the speaker; empty: the speaker's model.
std::filesystem::path resolve_model(const std::filesystem::path& given, const std::filesystem::path& speaker,
                                    SpeakerModel model);

}  // namespace lipmotion
