// How a model meets phones it has no parameters of (docs/PHONES.md). In training, a phone with
// too few frames joins the articulatorily nearest phone that has enough: its frames are pooled
// into that phone's statistics and it shares that phone's parameters (its parent). In
// generation two phones are rewritten from their neighbours before the parents apply, since no
// single phone stands for them: an unfitted HH takes the mouth of the vowel or glide after it,
// and an unfitted diphthong is split into its two parts (OY: OW then IY). Both rewrites look at
// most `lookahead` frames ahead, so that a stream stays causal with a fixed latency, and batch
// generation runs the same rewriter so that both give the same frames.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/frame_rate.hpp"
#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {

// Phones with fewer frames than `min_frames` back off to the nearest phone (articulation.hpp)
// that has that many, with a warning listing them; Error when no phone has.
Parents choose_parents(const std::array<std::size_t, phonetics::kPhoneCount>& counts, std::size_t min_frames);

// The rewrites' lookahead at a frame rate: 0.12 s, at least one frame.
std::size_t backoff_lookahead(const FrameRate& fps);

// What an unfitted phone becomes, for warnings: "R", "OW then IY", "the vowel after it (else AH)".
std::string describe_backoff(const Parents& parents, phonetics::PhoneId phone);

// Per-frame phones in, fitted phones out, in order. Pop after every push: a frame comes out as
// soon as the frames after it that its rewrite looks at have arrived (at once for phones that
// are not rewritten), at the latest `latency()` frames later or at finish().
class BackoffRewriter {
 public:
  BackoffRewriter(const Parents& parents, std::size_t lookahead);
  void push(phonetics::PhoneId phone);  // one of the 41 phones
  void finish();
  std::optional<phonetics::PhoneId> pop();
  // `lookahead` when the model lacks HH or a diphthong, else 0.
  std::size_t latency() const { return latency_; }

 private:
  phonetics::PhoneId raw(std::size_t frame) const { return ring_[frame % ring_.size()]; }
  bool decided(std::size_t frame, std::size_t run) const;
  phonetics::PhoneId decide(std::size_t frame, std::size_t run) const;
  phonetics::PhoneId onset(phonetics::PhoneId phone) const;  // the fitted phone a phone's first frame uses

  Parents parents_;
  std::size_t lookahead_, latency_;
  std::vector<phonetics::PhoneId> ring_;  // the raw phones of the frames not yet popped
  std::size_t arrived_ = 0, popped_ = 0;
  phonetics::PhoneId previous_ = phonetics::kNoPhone;  // the raw phone of the last frame popped
  std::size_t run_index_ = 0;                          // of the last frame popped, within its run of one phone
  bool finished_ = false;
};

// The whole sequence through a BackoffRewriter.
std::vector<phonetics::PhoneId> rewrite_phones(std::span<const phonetics::PhoneId> phones, const Parents& parents,
                                               std::size_t lookahead);

}  // namespace lipmotion::dynamics
