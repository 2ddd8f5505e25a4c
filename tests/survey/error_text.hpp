// The one line main() would print for what `action` throws ("no error" when it throws nothing):
// what the survey tests check error messages against.
#pragma once

#include <exception>
#include <functional>
#include <string>

#include "core/error.hpp"

namespace lipmotion::survey {

inline std::string error_text(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::exception& e) {
    return describe(e);
  }
  return "no error";
}

}  // namespace lipmotion::survey
