// Training on synthetic speech drawn from known phone models: EM never lowers the likelihood,
// the trained model finds the true phone boundaries, and threads do not change the result.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "align/decoder.hpp"
#include "align/emissions.hpp"
#include "align/trainer.hpp"
#include "core/error.hpp"

namespace lipmotion::align {
namespace {

// The features only set the frame rate here (the local mismatch window is measured in frames).
constexpr const char* kFeatureConfig = "TARGETRATE = 100000.0\n";
// The prior speaker's own configuration, to tell which one an adapted model keeps.
constexpr const char* kPriorConfig = "TARGETRATE = 100000.0\nNUMCEPS = 12\n";

constexpr phonetics::PhoneId kAH = 2, kB = 6, kIY = 17, kS = 28;

struct Synthetic {
  std::vector<TrainingUtterance> utterances;
  std::vector<std::vector<int>> boundaries;  // frame where each word starts and ends
};

// Each phone state emits around its own mean in 3-D; silence around zero. Words are phone
// sequences; pauses between words are random.
Synthetic make_corpus(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.4);
  std::uniform_int_distribution<int> state_frames(2, 5), pause(0, 12), edge(5, 15), word_pick(0, 3);
  const std::vector<std::vector<phonetics::PhoneId>> lexicon = {{kB, kIY}, {kS, kAH}, {kAH, kB, kS}, {kIY, kS}};
  const auto state_mean = [](phonetics::PhoneId phone, int state) -> Eigen::Vector3d {
    if (phone == phonetics::kSilence) return Eigen::Vector3d(0, 0, 0);
    return Eigen::Vector3d(std::cos(phone * 1.3 + state), std::sin(phone * 0.7 - state), 0.5 * state - 0.5) * 3.0;
  };
  Synthetic corpus;
  for (int u = 0; u < count; ++u) {
    std::vector<Eigen::Vector3d> frames;
    std::vector<int> bounds;
    const auto emit = [&](phonetics::PhoneId phone, int state, int n) {
      for (int i = 0; i < n; ++i)
        frames.push_back(state_mean(phone, state) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    };
    TrainingUtterance utt;
    utt.id = "u" + std::to_string(u);
    emit(phonetics::kSilence, 0, edge(rng));
    const int words = 3;
    for (int w = 0; w < words; ++w) {
      const auto& pron = lexicon[word_pick(rng)];
      utt.words.push_back({pron});
      bounds.push_back(static_cast<int>(frames.size()));
      for (phonetics::PhoneId p : pron)
        for (int s = 0; s < 3; ++s) emit(p, s, state_frames(rng));
      bounds.push_back(static_cast<int>(frames.size()));
      if (w + 1 < words) emit(phonetics::kSilence, 0, pause(rng));
    }
    emit(phonetics::kSilence, 0, edge(rng));
    utt.features.resize(static_cast<Eigen::Index>(frames.size()), 3);
    for (std::size_t t = 0; t < frames.size(); ++t)
      utt.features.row(static_cast<Eigen::Index>(t)) = frames[t].transpose();
    corpus.utterances.push_back(std::move(utt));
    corpus.boundaries.push_back(bounds);
  }
  return corpus;
}

TrainingOptions quick_options() {
  TrainingOptions options;
  options.flat_start_iterations = 5;
  options.max_mixtures = 2;
  options.iterations_per_split = 3;
  return options;
}

// The share of the true word boundaries that the model's alignments find within a frame; every
// word's decoded phones must be one of its pronunciations.
double boundaries_found(const AcousticModel& model, const Synthetic& corpus) {
  const StateScorer scorer(model);
  int close = 0, total = 0;
  for (std::size_t u = 0; u < corpus.utterances.size(); ++u) {
    const HmmGraph graph = build_sentence_graph(model, corpus.utterances[u].words);
    Emissions em;
    ViterbiWorkspace ws;
    compute_emissions(scorer, graph, corpus.utterances[u].features, em, corpus.utterances[u].digital_silence,
                      model.hmms[phonetics::kSilence].states);
    const Decoding d = decode(graph, em, ws, model.hmms[phonetics::kSilence].states);
    EXPECT_TRUE(d.found);
    EXPECT_GT(d.speech_margin, 1.0);
    std::vector<int> found;
    for (int w = 0; w < 3; ++w) {
      int first = -1, end = -1;
      std::vector<phonetics::PhoneId> phones;
      for (const DecodedSegment& s : d.segments)
        if (s.segment.word == w) {
          if (first < 0) first = s.first_frame;
          end = s.end_frame;
          phones.push_back(s.segment.phone);
        }
      EXPECT_EQ(phones, corpus.utterances[u].words[w].front()) << "utterance " << u << " word " << w;
      found.push_back(first);
      found.push_back(end);
    }
    for (std::size_t i = 0; i < found.size(); ++i) {
      total += 1;
      if (std::abs(found[i] - corpus.boundaries[u][i]) <= 1) close += 1;
    }
  }
  return static_cast<double>(close) / total;
}

TEST(Trainer, EmNeverLowersTheLikelihood) {
  const Synthetic corpus = make_corpus(24, 11);
  const TrainingOptions options = quick_options();
  const Eigen::Index D = 3;
  AcousticModel model = AcousticModel::prototype(Eigen::VectorXd::Zero(D), Eigen::VectorXd::Constant(D, 4.0),
                                                 Eigen::VectorXd::Constant(D, 0.01));
  double previous = -std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 12; ++pass) {
    if (pass == 6) split_mixtures(model, 2);  // splitting changes the model: start the watch again
    const PassStatistics stats = reestimate(model, corpus.utterances, options);
    if (pass != 6) {
      EXPECT_GE(stats.log_likelihood, previous - 1e-6 * std::abs(previous)) << "pass " << pass;
    }
    previous = stats.log_likelihood;
  }
}

TEST(Trainer, FindsTrueWordBoundariesAndIsDeterministic) {
  const Synthetic corpus = make_corpus(30, 5);
  TrainingOptions options = quick_options();
  options.threads = 1;
  const AcousticModel model = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  options.threads = 2;
  const AcousticModel again = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  for (std::size_t s = 0; s < model.states.size(); ++s) {
    ASSERT_EQ(model.states[s].means, again.states[s].means) << "state " << s;
    ASSERT_EQ(model.states[s].variances, again.states[s].variances);
  }
  EXPECT_EQ(model.phone_bigram, again.phone_bigram);

  EXPECT_GE(boundaries_found(model, corpus), 0.95);
  // The bigram learnt the lexicon's phone pairs: B is always followed by IY or S.
  EXPECT_GT(model.phone_bigram(kB, kIY), std::log(0.2));
  EXPECT_LT(model.phone_bigram(kB, kB), std::log(0.05));
  EXPECT_EQ(model.phone_bigram(kB, 0), -std::numeric_limits<double>::infinity());  // AA never occurs
  EXPECT_EQ(model.states.front().components(), 2);
}

TEST(Trainer, WordHmmsForFrequentPronunciationsKeepPhonesAndDeterminism) {
  const Synthetic corpus = make_corpus(30, 5);
  TrainingOptions options = quick_options();
  options.word_hmms.enabled = true;
  options.word_hmms.min_count = 5;
  options.word_hmms.iterations = 2;
  options.threads = 1;
  const AcousticModel model = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  options.threads = 2;
  const AcousticModel again = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  ASSERT_EQ(model.states.size(), again.states.size());
  for (std::size_t s = 0; s < model.states.size(); ++s) ASSERT_EQ(model.states[s].means, again.states[s].means) << s;
  // Each of the four words occurs about 22 times: all get a word HMM, sorted, 2 states a phone.
  const std::vector<std::vector<phonetics::PhoneId>> expected = {{kAH, kB, kS}, {kB, kIY}, {kIY, kS}, {kS, kAH}};
  ASSERT_EQ(model.word_hmms.size(), expected.size());
  for (std::size_t w = 0; w < expected.size(); ++w) {
    const WordHmm& word = model.word_hmms[w];
    EXPECT_EQ(word.pronunciation, expected[w]);
    ASSERT_EQ(word.hmm.emitting(), 2 * static_cast<int>(expected[w].size()));
    for (int s = 0; s < word.hmm.emitting(); ++s)
      EXPECT_EQ(word.phone_of_state(s), expected[w][static_cast<std::size_t>(s / 2)]);
    // Left to right without skips: each state goes to itself or the next.
    for (int s = 1; s <= word.hmm.emitting(); ++s)
      EXPECT_NEAR(word.hmm.transitions(s, s) + word.hmm.transitions(s, s + 1), 1.0, 1e-12);
    EXPECT_EQ(model.find_word_hmm(expected[w]), kHmmCount + static_cast<int>(w));
  }
  EXPECT_EQ(model.find_word_hmm(std::vector<phonetics::PhoneId>{kB}), -1);
  EXPECT_GE(boundaries_found(model, corpus), 0.95);
}

TEST(Trainer, WordHmmStatesAreClonedFromTheirPhones) {
  const Synthetic corpus = make_corpus(12, 8);
  TrainingOptions options = quick_options();
  const AcousticModel phones = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  AcousticModel model = phones;
  options.word_hmms.min_count = 1000;
  EXPECT_EQ(add_word_hmms(model, corpus.utterances, options), 0u);
  options.word_hmms.min_count = 1;
  options.word_hmms.states_per_phone = 2;
  ASSERT_EQ(add_word_hmms(model, corpus.utterances, options), 4u);
  model.validate();
  for (const WordHmm& word : model.word_hmms)
    for (int s = 0; s < word.hmm.emitting(); ++s) {
      // Of a phone's three states, word state 0 takes the first, word state 1 the last.
      const PhoneHmm& phone = phones.hmms[word.phone_of_state(s)];
      const int source = phone.states[s % 2 == 0 ? 0 : 2];
      EXPECT_EQ(model.states[static_cast<std::size_t>(word.hmm.states[static_cast<std::size_t>(s)])].means,
                phones.states[source].means);
      EXPECT_GE(word.hmm.states[static_cast<std::size_t>(s)], static_cast<int>(phones.states.size()));
    }
  EXPECT_EQ(add_word_hmms(model, corpus.utterances, options), 0u) << "a pronunciation gets one word HMM";
}

// `corpus` with `before` frames of digital silence in front of every utterance and `after` at its
// end: features as HTK gives them there (log energy LZERO in the last dimension), flagged.
Synthetic with_digital_silence(Synthetic corpus, Eigen::Index before, Eigen::Index after) {
  for (std::size_t u = 0; u < corpus.utterances.size(); ++u) {
    TrainingUtterance& utt = corpus.utterances[u];
    const Eigen::Index T = utt.features.rows();
    RowMatrix padded = RowMatrix::Zero(before + T + after, utt.features.cols());
    padded.col(utt.features.cols() - 1).setConstant(-1.0e10);
    padded.middleRows(before, T) = utt.features;
    utt.features = padded;
    utt.digital_silence.assign(static_cast<std::size_t>(before + T + after), true);
    std::fill_n(utt.digital_silence.begin() + before, T, false);
    for (int& b : corpus.boundaries[u]) b += static_cast<int>(before);
  }
  return corpus;
}

TEST(Trainer, DigitalSilenceTeachesNothingAndOnlySilenceLiesAtTheEdges) {
  const Synthetic corpus = make_corpus(30, 5);
  const Synthetic padded = with_digital_silence(corpus, 12, 7);
  TrainingOptions options = quick_options();
  const AcousticModel model = train_acoustic_model(padded.utterances, options, kFeatureConfig);
  // No state learnt anything from the floors.
  for (const DiagonalGmm& g : model.states) {
    EXPECT_LT(g.means.cwiseAbs().maxCoeff(), 100.0);
    EXPECT_LT(g.variances.maxCoeff(), 100.0);
  }
  EXPECT_GE(boundaries_found(model, padded), 0.95);

  // Before the first frame with sound and after the last only SIL's states; digital silence
  // between frames with sound is no evidence for any state.
  TrainingUtterance utt = padded.utterances[0];
  std::fill_n(utt.digital_silence.begin() + 40, 3, true);
  const HmmGraph graph = build_sentence_graph(model, utt.words);
  const StateScorer scorer(model);
  Emissions em;
  compute_emissions(scorer, graph, utt.features, em, utt.digital_silence, model.hmms[phonetics::kSilence].states);
  const std::vector<int>& silence = model.hmms[phonetics::kSilence].states;
  for (std::size_t c = 0; c < em.used_states.size(); ++c) {
    const bool is_silence = std::find(silence.begin(), silence.end(), em.used_states[c]) != silence.end();
    const auto column = static_cast<Eigen::Index>(c);
    EXPECT_EQ(em.state_log_likelihood(0, column), is_silence ? 0.0 : kLogZero);
    EXPECT_EQ(em.state_log_likelihood(em.frames() - 1, column), is_silence ? 0.0 : kLogZero);
    EXPECT_EQ(em.state_log_likelihood(41, column), 0.0);
  }
  EXPECT_EQ(em.sound_frames, corpus.utterances[0].features.rows() - 3);

  // The score is the mean over the frames with sound, close to what the utterance scores without
  // the zeros.
  ViterbiWorkspace ws;
  const Decoding with_zeros = decode(graph, em, ws, silence);
  compute_emissions(scorer, graph, corpus.utterances[0].features, em);
  const Decoding without = decode(graph, em, ws, silence);
  ASSERT_TRUE(with_zeros.found && without.found);
  EXPECT_NEAR(with_zeros.score(), without.score(), 2.0);
  EXPECT_TRUE(std::isfinite(with_zeros.speech_margin));

  // An utterance that is digital silence throughout is left out of training.
  Synthetic silent = with_digital_silence(make_corpus(1, 3), 0, 0);
  silent.utterances[0].digital_silence.assign(silent.utterances[0].digital_silence.size(), true);
  EXPECT_THROW(train_acoustic_model(silent.utterances, options, kFeatureConfig), Error);
}

// A labeller's convention: references that start every word on the faint breath before it, up
// to `lead` frames of the silence (as GRID's often start first words). The corpus's boundaries
// become the references'.
Synthetic with_breath_references(Synthetic corpus, int lead) {
  Eigen::RowVectorXd breath(3);  // dynamic: a fixed-size row trips GCC 12's -Warray-bounds here
  breath << 0.8, -0.8, -0.8;     // 3.5 noise deviations from silence
  for (std::size_t u = 0; u < corpus.utterances.size(); ++u) {
    std::vector<int>& bounds = corpus.boundaries[u];
    for (std::size_t w = 0; 2 * w < bounds.size(); ++w) {
      const int previous_end = w == 0 ? 0 : bounds[2 * w - 1];
      const int onset = bounds[2 * w];
      bounds[2 * w] = std::max(previous_end, onset - lead);
      for (int t = bounds[2 * w]; t < onset; ++t) corpus.utterances[u].features.row(t) += breath;
      corpus.utterances[u].word_frames.push_back({bounds[2 * w], bounds[2 * w + 1]});
    }
  }
  return corpus;
}

TEST(Trainer, ReferenceTimesTeachTheReferencesConvention) {
  const Synthetic corpus = with_breath_references(make_corpus(30, 5), 3);
  TrainingOptions options = quick_options();
  const AcousticModel free = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  options.reference_times.enabled = true;
  options.reference_times.tolerance_frames = 0;
  const AcousticModel confined = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  // Trained freely, SIL takes the breaths: the word starts stay at the onsets, after the references'.
  const double free_found = boundaries_found(free, corpus);
  EXPECT_LT(free_found, 0.8);
  EXPECT_GE(boundaries_found(confined, corpus), 0.9);
  EXPECT_GT(boundaries_found(confined, corpus), free_found + 0.15);

  // EM over the paths the references allow never lowers their likelihood either.
  AcousticModel model = AcousticModel::prototype(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Constant(3, 4.0),
                                                 Eigen::VectorXd::Constant(3, 0.01));
  double previous = -std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 6; ++pass) {
    const PassStatistics stats = reestimate(model, corpus.utterances, options);
    EXPECT_GE(stats.log_likelihood, previous - 1e-6 * std::abs(previous)) << "pass " << pass;
    EXPECT_EQ(stats.utterances, corpus.utterances.size());
    previous = stats.log_likelihood;
  }

  // References too short for their words, or for other words, train the utterance freely.
  Synthetic wrong = corpus;
  wrong.utterances[0].word_frames[1].end = wrong.utterances[0].word_frames[1].first + 1;
  wrong.utterances[1].word_frames.pop_back();
  const PassStatistics stats = reestimate(model, wrong.utterances, options);
  EXPECT_EQ(stats.utterances, corpus.utterances.size());
  options.reference_times.tolerance_frames = -1;
  EXPECT_THROW(options.validate(), UsageError);
}

// The corpus as another voice would say it: every frame moved, silence too.
Synthetic shifted(Synthetic corpus, const Eigen::Vector3d& offset) {
  for (TrainingUtterance& u : corpus.utterances) u.features.rowwise() += offset.transpose();
  return corpus;
}

TEST(Trainer, MapPassMixesTheStatisticsWithThePriorAsItsDefinitionSays) {
  TrainingOptions options = quick_options();
  options.held_out.folds = 0;
  const AcousticModel prior = train_acoustic_model(make_corpus(30, 5).utterances, options, kFeatureConfig);
  const Synthetic voice = shifted(make_corpus(20, 9), Eigen::Vector3d(0.6, -0.4, 0.3));
  // From the same model both passes have the same posteriors: the ML pass gives each component's
  // sum gamma x / sum gamma and its weight, from which the MAP estimates follow by definition.
  AcousticModel ml = prior;
  reestimate(ml, voice.utterances, options);
  options.adaptation = {.prior_weight = 7.0, .variances = true, .weights = true, .iterations = 1};
  AcousticModel map = prior;
  map_reestimate(map, prior, voice.utterances, options);
  const double tau = options.adaptation.prior_weight;
  int checked = 0;
  for (std::size_t s = 0; s < prior.states.size(); ++s) {
    const DiagonalGmm &p = prior.states[s], &m = ml.states[s], &a = map.states[s];
    // The component occupancies n_k, from the first dimension's mean: a = (tau p + n m) / (tau + n).
    Eigen::VectorXd n(p.components());
    for (Eigen::Index k = 0; k < p.components(); ++k) {
      const double lambda = (a.means(k, 0) - p.means(k, 0)) / (m.means(k, 0) - p.means(k, 0));
      n[k] = tau * lambda / (1.0 - lambda);
    }
    if (!(n.array() > 2.0).all() || !std::isfinite(n.sum())) continue;  // ML keeps what little data cannot move
    for (Eigen::Index k = 0; k < p.components(); ++k) {
      for (Eigen::Index d = 1; d < 3; ++d)
        EXPECT_NEAR(a.means(k, d), (tau * p.means(k, d) + n[k] * m.means(k, d)) / (tau + n[k]), 1e-6) << s;
      for (Eigen::Index d = 0; d < 3; ++d) {
        if (m.variances(k, d) <= ml.variance_floor[d] || a.variances(k, d) <= map.variance_floor[d])
          continue;  // floored
        const double prior_second = p.variances(k, d) + p.means(k, d) * p.means(k, d);
        const double data_second = m.variances(k, d) + m.means(k, d) * m.means(k, d);
        EXPECT_NEAR(a.variances(k, d),
                    (tau * prior_second + n[k] * data_second) / (tau + n[k]) - a.means(k, d) * a.means(k, d), 1e-6)
            << s;
      }
      EXPECT_NEAR(m.weights[k], n[k] / n.sum(), 1e-6) << s;
      EXPECT_NEAR(a.weights[k], (tau * p.weights[k] + n[k]) / (tau + n.sum()), 1e-6) << s;
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);

  // tau weighs the prior: with a huge one the Gaussians stay the prior's.
  options.adaptation.prior_weight = 1e6;
  AcousticModel stiff = prior;
  map_reestimate(stiff, prior, voice.utterances, options);
  for (std::size_t s = 0; s < prior.states.size(); ++s)
    EXPECT_LT((stiff.states[s].means - prior.states[s].means).cwiseAbs().maxCoeff(), 1e-3) << s;

  // The prior's transitions are kept, unless asked for: then they are the ML pass's.
  bool ml_moved_them = false;
  for (std::size_t h = 0; h < prior.hmms.size(); ++h) {
    EXPECT_EQ(map.hmms[h].transitions, prior.hmms[h].transitions) << h;
    ml_moved_them = ml_moved_them || (ml.hmms[h].transitions - prior.hmms[h].transitions).cwiseAbs().maxCoeff() > 1e-6;
  }
  EXPECT_TRUE(ml_moved_them) << "the voice's data must teach other transitions, or this checks nothing";
  options.adaptation.transitions = true;
  AcousticModel timed = prior;
  map_reestimate(timed, prior, voice.utterances, options);
  for (std::size_t h = 0; h < prior.hmms.size(); ++h)
    EXPECT_LT((timed.hmms[h].transitions - ml.hmms[h].transitions).cwiseAbs().maxCoeff(), 1e-9) << h;
}

TEST(Trainer, AdaptsAPriorModelWithWordHmmsToANewVoice) {
  TrainingOptions options = quick_options();
  options.held_out.folds = 0;
  options.word_hmms = {.enabled = true, .min_count = 5, .iterations = 2};
  const AcousticModel prior = train_acoustic_model(make_corpus(30, 5).utterances, options, kPriorConfig);
  ASSERT_FALSE(prior.word_hmms.empty());
  const Synthetic voice = shifted(make_corpus(12, 21), Eigen::Vector3d(0.9, -0.7, 0.5));
  TrainingOptions adapt = quick_options();
  adapt.held_out.folds = 0;
  adapt.adaptation.prior_weight = 5.0;
  const AcousticModel adapted = adapt_acoustic_model(prior, voice.utterances, adapt);
  // The prior's phone HMMs, its word HMMs and their states left out, its features kept.
  EXPECT_TRUE(adapted.word_hmms.empty());
  EXPECT_EQ(adapted.feature_config, kPriorConfig);
  std::size_t phone_states = 0;
  for (const PhoneHmm& hmm : prior.hmms) phone_states += hmm.states.size();
  EXPECT_EQ(adapted.states.size(), phone_states - 1);  // sp shares SIL's middle state
  EXPECT_GE(boundaries_found(adapted, voice), 0.95);
  adapted.validate();
  TrainingUtterance flat = voice.utterances.front();
  flat.features.conservativeResize(Eigen::NoChange, 2);
  EXPECT_THROW(adapt_acoustic_model(prior, std::vector<TrainingUtterance>{flat}, adapt), Error);
}

// The corpus as a voice whose every frame is A x + b of the original's.
Synthetic transformed(Synthetic corpus, const Eigen::Matrix3d& A, const Eigen::Vector3d& b) {
  for (TrainingUtterance& u : corpus.utterances) u.features = (u.features * A.transpose()).rowwise() + b.transpose();
  return corpus;
}

// The largest distance of `model`'s means from `prior`'s mapped by A mu + b, over `states`.
double mllr_error(const AcousticModel& model, const AcousticModel& prior, const Eigen::Matrix3d& A,
                  const Eigen::Vector3d& b, const std::vector<std::size_t>& states) {
  double worst = 0.0;
  for (std::size_t s : states) {
    const RowMatrix expected = (prior.states[s].means * A.transpose()).rowwise() + b.transpose();
    worst = std::max(worst, (model.states[s].means - expected).cwiseAbs().maxCoeff());
  }
  return worst;
}

std::vector<std::size_t> speech_states(const AcousticModel& model) {
  const std::vector<int>& silence = model.hmms[phonetics::kSilence].states;
  std::vector<std::size_t> states;
  for (std::size_t s = 0; s < model.states.size(); ++s)
    if (std::find(silence.begin(), silence.end(), static_cast<int>(s)) == silence.end()) states.push_back(s);
  return states;
}

TEST(Trainer, MllrRecoversAnAffineVoiceAndNeverLowersTheLikelihood) {
  TrainingOptions options = quick_options();
  options.held_out.folds = 0;
  const AcousticModel prior = train_acoustic_model(make_corpus(30, 5).utterances, options, kFeatureConfig);
  Eigen::Matrix3d A;
  A << 0.9, 0.25, 0.0, -0.15, 1.1, 0.1, 0.05, -0.1, 0.85;
  const Eigen::Vector3d b(0.7, -0.5, 0.4);
  const Synthetic voice = transformed(make_corpus(30, 9), A, b);
  std::vector<std::size_t> all(prior.states.size());
  for (std::size_t s = 0; s < all.size(); ++s) all[s] = s;
  ASSERT_GT(mllr_error(prior, prior, A, b, all), 0.5) << "the voice must differ from the prior's";

  options.adaptation.mllr_silence_class = false;  // one global transform
  AcousticModel model = prior;
  double previous = -std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 5; ++pass) {
    const PassStatistics stats = mllr_reestimate(model, prior, voice.utterances, options);
    EXPECT_GE(stats.log_likelihood, previous - 1e-6 * std::abs(previous)) << "pass " << pass;
    previous = stats.log_likelihood;
  }
  // Every Gaussian moved by the voice's transform, those of states the voice visits little too.
  EXPECT_LT(mllr_error(model, prior, A, b, all), 0.1);
  for (std::size_t s = 0; s < prior.states.size(); ++s) {
    EXPECT_EQ(model.states[s].variances, prior.states[s].variances) << s;
    EXPECT_EQ(model.states[s].weights, prior.states[s].weights) << s;
  }
  for (std::size_t h = 0; h < prior.hmms.size(); ++h) EXPECT_EQ(model.hmms[h].transitions, prior.hmms[h].transitions);

  // A block-diagonal transform (one block per dimension here) recovers a diagonal A.
  const Eigen::Matrix3d diagonal = Eigen::Vector3d(0.8, 1.2, 0.9).asDiagonal();
  const Synthetic scaled = transformed(make_corpus(30, 9), diagonal, b);
  options.adaptation.mllr_blocks = 3;
  AcousticModel blocks = prior;
  for (int pass = 0; pass < 4; ++pass) mllr_reestimate(blocks, prior, scaled.utterances, options);
  EXPECT_LT(mllr_error(blocks, prior, diagonal, b, all), 0.1);
  options.adaptation.mllr_blocks = 2;  // does not divide 3 dimensions
  EXPECT_THROW(mllr_reestimate(blocks, prior, scaled.utterances, options), Error);

  // MLLR then MAP through adapt_acoustic_model: the transformed voice's words are found.
  options.adaptation = {.mllr_iterations = 3};
  const AcousticModel adapted = adapt_acoustic_model(prior, voice.utterances, options);
  EXPECT_GE(boundaries_found(adapted, voice), 0.95);
}

TEST(Trainer, MllrKeepsTheIdentityForAClassWithTooLittleData) {
  TrainingOptions options = quick_options();
  options.held_out.folds = 0;
  const AcousticModel prior = train_acoustic_model(make_corpus(30, 5).utterances, options, kFeatureConfig);
  const Eigen::Vector3d b(0.7, -0.5, 0.4);
  // One utterance with three frames of silence at each edge and no pauses: plenty of speech for
  // the speech class's 12 parameters, too little silence for the silence class's.
  const Synthetic voice = transformed(make_corpus(1, 9), Eigen::Matrix3d::Identity(), b);
  const TrainingUtterance& full = voice.utterances.front();
  const std::vector<int>& bounds = voice.boundaries.front();
  TrainingUtterance clipped = full;
  std::vector<Eigen::Index> rows;
  for (int t = bounds.front() - 3; t < bounds.front(); ++t) rows.push_back(t);
  for (std::size_t w = 0; w + 1 < bounds.size(); w += 2)
    for (int t = bounds[w]; t < bounds[w + 1]; ++t) rows.push_back(t);
  for (int t = bounds.back(); t < bounds.back() + 3; ++t) rows.push_back(t);
  clipped.features.resize(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i)
    clipped.features.row(static_cast<Eigen::Index>(i)) = full.features.row(rows[i]);
  options.adaptation.mllr_silence_class = true;
  AcousticModel model = prior;
  mllr_reestimate(model, prior, std::vector<TrainingUtterance>{clipped}, options);
  for (int s : prior.hmms[phonetics::kSilence].states)
    EXPECT_EQ(model.states[static_cast<std::size_t>(s)].means, prior.states[static_cast<std::size_t>(s)].means) << s;
  double moved = 0.0;
  for (std::size_t s : speech_states(prior))
    moved = std::max(moved, (model.states[s].means - prior.states[s].means).cwiseAbs().maxCoeff());
  EXPECT_GT(moved, 0.1);
}

TEST(Trainer, RefusalStatisticsComeFromHeldOutUtterances) {
  const Synthetic corpus = make_corpus(16, 4);
  TrainingOptions options = quick_options();
  options.held_out.folds = 0;
  const AcousticModel own = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  options.held_out = {.folds = 4, .min_utterances = 100};
  const AcousticModel held_out = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  EXPECT_EQ(own.mismatches.count, 16u);
  EXPECT_EQ(held_out.mismatches.count, 16u);  // every fold held out: fewer than 100 utterances
  // The same model; only the statistics differ, unseen utterances scoring no better.
  EXPECT_EQ(own.states.front().means, held_out.states.front().means);
  EXPECT_LE(held_out.scores.mean, own.scores.mean + 1e-9);
  // Each held-out utterance aligned to the next one's words as well (a wrong transcript): those
  // whose transcript fits fall further below free recognition than any right one.
  EXPECT_EQ(own.wrong_local_mismatches.count, 0u);
  EXPECT_GE(held_out.wrong_local_mismatches.count, 8u);
  EXPECT_LE(held_out.wrong_local_mismatches.count, 16u);
  EXPECT_GT(held_out.wrong_local_mismatches.minimum, held_out.local_mismatches.maximum);
  options.held_out.min_utterances = 4;  // one fold of four utterances is enough
  EXPECT_EQ(train_acoustic_model(corpus.utterances, options, kFeatureConfig).mismatches.count, 4u);
  options.held_out.max_corpus = 15;  // a larger corpus keeps its own figures
  const AcousticModel large = train_acoustic_model(corpus.utterances, options, kFeatureConfig);
  EXPECT_EQ(large.mismatches.count, 16u);
  EXPECT_EQ(large.mismatches.mean, own.mismatches.mean);
  EXPECT_EQ(large.wrong_local_mismatches.count, 0u);
}

TEST(Trainer, RejectsUnusableInput) {
  EXPECT_THROW(train_acoustic_model({}, quick_options(), kFeatureConfig), Error);
  Synthetic corpus = make_corpus(1, 3);
  corpus.utterances[0].features.conservativeResize(4, Eigen::NoChange);  // far too short
  EXPECT_THROW(train_acoustic_model(corpus.utterances, quick_options(), kFeatureConfig), Error);
  TrainingOptions bad = quick_options();
  bad.max_mixtures = 0;
  EXPECT_THROW(bad.validate(), UsageError);
  bad = quick_options();
  bad.word_hmms.states_per_phone = 0;
  EXPECT_THROW(bad.validate(), UsageError);
  bad = quick_options();
  bad.word_hmms.mixtures = 1;  // fewer than the phones' 2
  EXPECT_THROW(bad.validate(), UsageError);
  bad = quick_options();
  bad.adaptation.prior_weight = 0.0;
  EXPECT_THROW(bad.validate(), UsageError);
  for (const int iterations : {-1, 101}) {
    bad = quick_options();
    bad.adaptation.mllr_iterations = iterations;
    EXPECT_THROW(bad.validate(), UsageError) << iterations;
  }
  bad = quick_options();
  bad.adaptation.mllr_blocks = 0;
  EXPECT_THROW(bad.validate(), UsageError);
  bad = quick_options();
  bad.held_out.folds = -1;
  EXPECT_THROW(bad.validate(), UsageError);
}

TEST(Trainer, SplitMixturesKeepsTheDensityNormalised) {
  AcousticModel model =
      AcousticModel::prototype(Eigen::Vector2d(1, -1), Eigen::Vector2d(4, 1), Eigen::Vector2d::Constant(0.01));
  split_mixtures(model, 3);
  const DiagonalGmm& g = model.states[0];
  ASSERT_EQ(g.components(), 3);
  EXPECT_NEAR(g.weights.sum(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(g.weights.maxCoeff(), 0.5);  // 1 -> (0.5, 0.5) -> (0.25, 0.5, 0.25)
  // Splitting keeps the mixture's mean; the split halves sit 0.2 sd either side of their parent.
  EXPECT_NEAR(g.weights.dot(g.means.col(0)), 1.0, 1e-12);
  EXPECT_NEAR(g.means(0, 0), 1.0 + 2 * 0.2 * 2.0, 1e-12);
  model.feature_config = kFeatureConfig;
  model.validate();
}

}  // namespace
}  // namespace lipmotion::align
