// CLI11 reads "-1" into an unsigned option as 2^64 - 1 and "18446744073709551616" as the same
// (strtoull's wrap-around). Every unsigned option of every subcommand gets a check on its text
// first, so both are refused as usage errors instead of becoming a seed nobody asked for.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace decant::cli {

inline void CheckUnsignedOptions(CLI::App& app) {
  static const CLI::Validator kUnsigned(
      [](std::string& text) -> std::string {
        std::uint64_t v = 0;
        const char* end = text.data() + text.size();
        const auto r = std::from_chars(text.data(), end, v);
        if (text.empty() || r.ec != std::errc() || r.ptr != end)
          return "'" + text + "' is not an integer in [0, 18446744073709551615]";
        return {};
      },
      "UINT in [0, 2^64-1]");
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_name().rfind("UINT", 0) == 0) option->check(kUnsigned);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    CheckUnsignedOptions(*sub);
}

}  // namespace decant::cli
