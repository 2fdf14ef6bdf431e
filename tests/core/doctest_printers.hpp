#pragma once
// How doctest prints the core's enums in failure messages.
#include <doctest/doctest.h>

#include <string>

#include "wbc/core/model_builder.hpp"
#include "wbc/core/status.hpp"

namespace doctest {
template <>
struct StringMaker<wbc::Status> {
  static String convert(wbc::Status s) { return wbc::describe(s); }
};
template <>
struct StringMaker<wbc::ModelBuildCode> {
  static String convert(wbc::ModelBuildCode c) {
    return (std::to_string(static_cast<int>(c)) + " (" + wbc::describe(c) + ")").c_str();
  }
};
}  // namespace doctest
