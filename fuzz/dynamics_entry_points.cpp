// The dynamics models (lipmotion train's JSON) and the stream of labels that `stream` reads.
#include "fuzz/fuzz_support.hpp"

#include <random>
#include <sstream>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "dynamics/model.hpp"
#include "dynamics/tasks.hpp"

namespace lipmotion::fuzz {
namespace fs = std::filesystem;

namespace {

// A phone sequence over every phone, a few frames each: generation reaches every table row.
std::vector<phonetics::PhoneId> every_phone() {
  std::vector<phonetics::PhoneId> phones;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    phones.insert(phones.end(), 3, static_cast<phonetics::PhoneId>(p));
  return phones;
}

}  // namespace

void fuzz_dynamics_model(std::span<const std::uint8_t> input) {
  const fs::path file = input_file(input, ".json");
  std::unique_ptr<dynamics::DynamicsModel> model;
  parse_or_clean_error(file, [&] { model = dynamics::load_model(file); });
  if (!model) return;
  const std::vector<phonetics::PhoneId> phones = every_phone();
  std::mt19937_64 rng(0);
  parse_or_clean_error(file, [&] {
    model->most_likely(phones);
    model->sample(phones, rng);
    if (const dynamics::AudioConditioning* conditioning = model->audio_conditioning()) {
      const FeatureMatrix audio =
          FeatureMatrix::Ones(static_cast<Eigen::Index>(phones.size()), conditioning->audio_features());
      model->most_likely(phones, dynamics::Generation::motion_filtered, dynamics::kDefaultResidualSeed, &audio);
    }
  });
  const fs::path saved = scratch_folder() / "saved.json";
  try {
    dynamics::save_model(*model, saved);
  } catch (const std::exception& e) {
    expect_clean_error(e, saved.string());
    return;
  }
  try {
    dynamics::load_model(saved);
  } catch (const std::exception& e) {
    throw Violation("a model that loads and saves does not load again: " + shorten(describe(e)));
  }
}

void fuzz_stream(std::span<const std::uint8_t> input) {
  dynamics::StreamOptions options;
  // A small model (the shipped hmm with a small audio conditioning): the shipped dpds.json, with its
  // conditioning's weights, takes longer to load than the stream's lines take to fuzz.
  options.model = fs::path(LIPMOTION_SOURCE_DIR) / "fuzz/seeds/dynamics_model/hmm_with_audio_conditioning.json";
  options.fps = FrameRate{25, 1};
  // A minute keeps each run short; the bound itself is what is checked.
  options.max_duration = 60;
  std::istringstream in(std::string(reinterpret_cast<const char*>(input.data()), input.size()));
  std::ostringstream out;
  try {
    dynamics::stream_track(options, in, out);
  } catch (const std::exception& e) {
    expect_clean_error(e, "stdin");
  }
}

}  // namespace lipmotion::fuzz
