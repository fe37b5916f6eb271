// A CLI11 check for a positive, finite number whose message a user can read (CLI11's
// PositiveNumber says "Value 0 not in range 0.000000 to 179769313486...": 300 digits).
#pragma once

#include <cmath>
#include <cstddef>
#include <string>

#include <CLI/CLI.hpp>

namespace camcalib::app {

inline CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::size_t used = 0;
        double value = 0.0;
        try {
          value = std::stod(text, &used);
        } catch (...) {
          used = 0;
        }
        if (used == 0 || used != text.size() || !std::isfinite(value) || !(value > 0.0)) {
          return "must be a positive number, not " + text;
        }
        return std::string();
      },
      "POSITIVE");
}

}  // namespace camcalib::app
