// Whole files written atomically and JSON files read with errors that name them.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace decant {

// Writes `bytes` to `path` through a temporary name and a rename; throws InputError naming the
// file when it cannot be written (the temporary is removed).
void WriteFileAtomically(const std::filesystem::path& path, const std::string& bytes);

// `json`, indented by one, atomically.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& json);

// Parses `path`; throws InputError "<what> '<path>': cannot open" or "...: not valid JSON: ...".
nlohmann::json ReadJsonFile(const std::filesystem::path& path, const std::string& what);

}  // namespace decant
