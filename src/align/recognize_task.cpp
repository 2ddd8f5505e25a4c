// `lipmotion recognize`: the phones of speech without its words.
#include "align/tasks.hpp"

#include <fmt/format.h>

#include "align/features.hpp"
#include "align/task_support.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "phonetics/label_io.hpp"

namespace lipmotion::align {

void RecognizeRequest::validate() const {
  options.validate();
  AlignOptions limits;
  limits.max_score_deviations = max_score_deviations;
  limits.validate();
  if (media.empty()) throw UsageError("no media file given");
}

phonetics::Alignment recognize_speech(const RecognizeRequest& request) {
  request.validate();
  LoadedModel loaded = load_model(model_or_default(request.model));
  const Utterance utterance = load_utterance(request.media, loaded.features);
  const Aligner aligner(std::move(loaded.model));
  phonetics::Alignment alignment;
  try {
    alignment = aligner.recognize(utterance, request.options);
  } catch (const Error&) {
    std::throw_with_nested(Error("cannot recognise its phones", request.media));
  }
  AlignOptions limits;
  limits.max_score_deviations = request.max_score_deviations;
  if (*alignment.score < aligner.score_threshold(limits))
    throw Error(
        fmt::format("cannot recognise its phones: score {:.4g} per frame, while the model's training utterances "
                    "score {:.2f} +- {:.2f} (not this speaker's speech)",
                    *alignment.score, aligner.model().scores.mean, aligner.model().scores.stddev),
        request.media);
  alignment.audio = request.media.filename().string();
  info("{}: score {:.3f} per frame, {} phones", request.media.string(), *alignment.score,
       speech_phones(alignment).size());
  return alignment;
}

void RecognizeTask::validate() const {
  RecognizeRequest::validate();
  check_output(output, {media, model_or_default(model)});
}

phonetics::Alignment run_recognize(const RecognizeTask& task) {
  task.validate();
  phonetics::Alignment alignment = recognize_speech(task);
  phonetics::write_alignment(task.output, alignment);
  return alignment;
}

}  // namespace lipmotion::align
