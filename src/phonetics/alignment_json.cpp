// The alignment JSON (docs/FORMATS.md, "Alignments").
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"
#include "phonetics/label_formats.hpp"

namespace lipmotion::phonetics::label_formats {
namespace fs = std::filesystem;
namespace {

using Json = nlohmann::json;

std::size_t line_at(std::string_view text, std::size_t byte) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

const Json& member(const Json& object, const char* key, const std::string& where, const fs::path& file) {
  const auto it = object.find(key);
  if (it == object.end()) throw Error(fmt::format("{}: missing \"{}\"", where, key), file);
  return *it;
}

double number(const Json& object, const char* key, const std::string& where, const fs::path& file) {
  const Json& value = member(object, key, where, file);
  if (!value.is_number()) throw Error(fmt::format("{}.{}: expected a number", where, key), file);
  return value.get<double>();
}

std::string text_of(const Json& object, const char* key, const std::string& where, const fs::path& file) {
  const Json& value = member(object, key, where, file);
  if (!value.is_string()) throw Error(fmt::format("{}.{}: expected a string", where, key), file);
  return value.get<std::string>();
}

// "transcript_fit": finite figures, positive limits, a null local limit for an aligner without a
// local check.
Alignment::TranscriptFit read_transcript_fit(const Json& object, const fs::path& file) {
  const std::string at = "transcript_fit";
  if (!object.is_object()) throw Error(at + ": expected an object", file);
  Alignment::TranscriptFit fit;
  fit.mismatch = number(object, "mismatch", at, file);
  fit.mismatch_limit = number(object, "mismatch_limit", at, file);
  fit.local_mismatch = number(object, "local_mismatch", at, file);
  const Json& local_limit = member(object, "local_mismatch_limit", at, file);
  fit.local_mismatch_limit = local_limit.is_null() ? std::numeric_limits<double>::infinity()
                                                   : number(object, "local_mismatch_limit", at, file);
  if (!(fit.mismatch_limit > 0.0 && fit.local_mismatch_limit > 0.0))
    throw Error(at + ": the limits must be positive", file);
  return fit;
}

const Json& array(const Json& object, const char* key, const std::string& where, const fs::path& file) {
  const Json& value = member(object, key, where, file);
  if (!value.is_array())
    throw Error(fmt::format("{}{}: expected an array", where.empty() ? "" : where + ".", key), file);
  return value;
}

std::vector<PhoneInterval> read_phones(const Json& list, const std::string& where, const fs::path& file) {
  std::vector<PhoneInterval> phones;
  IntervalChecker checker(file);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = fmt::format("{}[{}]", where, i);
    if (!list[i].is_object()) throw Error(at + ": expected an object", file);
    PhoneInterval phone;
    const std::string label = text_of(list[i], "phone", at, file);
    const auto id = find_phone(label);
    if (!id || *id == kNoPhone) throw Error(fmt::format("{}: unknown phone label '{}'", at, shorten(label)), file);
    phone.phone = *id;
    phone.start = number(list[i], "start", at, file);
    phone.end = number(list[i], "end", at, file);
    checker.check(phone.start, phone.end, at);
    phones.push_back(phone);
  }
  return phones;
}

nlohmann::ordered_json phones_json(const std::vector<PhoneInterval>& phones) {
  auto list = nlohmann::ordered_json::array();
  for (const PhoneInterval& p : phones)
    list.push_back(nlohmann::ordered_json{{"phone", phone_name(p.phone)}, {"start", p.start}, {"end", p.end}});
  return list;
}

}  // namespace

Alignment read_json(std::string_view text, const fs::path& file) {
  Json root;
  try {
    root = Json::parse(text);
  } catch (const Json::parse_error& e) {
    std::string reason = e.what();
    if (const auto colon = reason.rfind(": "); colon != std::string::npos) reason = reason.substr(colon + 2);
    // The parser's reason quotes the token it stopped at, which may be most of the file.
    throw Error(
        fmt::format("line {}: not valid JSON ({})", line_at(text, e.byte == 0 ? 0 : e.byte - 1), shorten(reason)),
        file);
  } catch (const Json::exception& e) {  // a number too large for a double: no position to name
    throw Error(fmt::format("not valid JSON ({})", shorten(e.what())), file);
  }
  if (!root.is_object()) throw Error("expected a JSON object with \"words\" and \"phones\"", file);
  Alignment alignment;
  if (const auto it = root.find("audio"); it != root.end()) {
    if (!it->is_string()) throw Error("audio: expected a string", file);
    alignment.audio = it->get<std::string>();
  }
  if (root.contains("duration")) {
    alignment.duration = number(root, "duration", "alignment", file);
    if (!(alignment.duration > 0.0)) throw Error("duration: must be positive", file);
  }
  if (const auto it = root.find("score"); it != root.end() && !it->is_null()) {
    if (!it->is_number()) throw Error("score: expected a number", file);
    alignment.score = it->get<double>();
  }
  if (const auto it = root.find("transcript_fit"); it != root.end() && !it->is_null())
    alignment.transcript_fit = read_transcript_fit(*it, file);
  alignment.phones = read_phones(array(root, "phones", "", file), "phones", file);
  const Json& words = array(root, "words", "", file);
  IntervalChecker checker(file);
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::string at = fmt::format("words[{}]", i);
    if (!words[i].is_object()) throw Error(at + ": expected an object", file);
    WordInterval word;
    word.word = text_of(words[i], "word", at, file);
    word.start = number(words[i], "start", at, file);
    word.end = number(words[i], "end", at, file);
    checker.check(word.start, word.end, at);
    if (words[i].contains("phones"))
      word.phones = read_phones(array(words[i], "phones", at, file), at + ".phones", file);
    for (std::size_t k = 0; k < word.phones.size(); ++k) {
      if (!phone_within(word.phones[k], word))
        throw Error(fmt::format("{}.phones[{}]: phone lies outside its word", at, k), file);
    }
    alignment.words.push_back(std::move(word));
  }
  finish(alignment, file);
  return alignment;
}

void write_json(std::ostream& out, const Alignment& alignment) {
  nlohmann::ordered_json root;
  root["audio"] = alignment.audio;
  root["duration"] = alignment.duration;
  nlohmann::ordered_json words = nlohmann::ordered_json::array();
  for (const WordInterval& w : alignment.words)
    words.push_back(nlohmann::ordered_json{
        {"word", w.word}, {"start", w.start}, {"end", w.end}, {"phones", phones_json(w.phones)}});
  root["words"] = std::move(words);
  root["phones"] = phones_json(alignment.phones);
  if (alignment.score) root["score"] = *alignment.score;
  if (const auto& fit = alignment.transcript_fit)
    root["transcript_fit"] = {
        {"mismatch", fit->mismatch},
        {"mismatch_limit", fit->mismatch_limit},
        {"local_mismatch", fit->local_mismatch},
        {"local_mismatch_limit",
         std::isfinite(fit->local_mismatch_limit) ? nlohmann::ordered_json(fit->local_mismatch_limit) : nullptr}};
  out << root.dump(1) << '\n';
}

}  // namespace lipmotion::phonetics::label_formats
