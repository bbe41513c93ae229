// Whole files written atomically and JSON files read with errors that name them.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace decant {

// Writes `bytes` to `path` through a temporary name and a rename; throws InputError naming the
// file and the reason ("disk full" when the disk is) when it cannot be written; the temporary is
// removed, and `path` keeps what it held.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& bytes);

// The whole of the file at `path`, read with POSIX calls in as few reads as its size allows (a
// copy through std::istreambuf_iterator takes a character at a time: about 1 ms a megabyte, and
// a frame's PNGs and a network's weights are megabytes). nullopt when it cannot be opened or
// read.
std::optional<std::string> ReadWholeFile(const std::filesystem::path& path);

// What errno `error` means for a write, "disk full (...)" for ENOSPC, EDQUOT and EFBIG.
std::string WriteErrorText(int error);

// A value, or null when there is none (a figure that needs truth the sequence lacks, a lead the
// paper's controller does not have).
template <typename T>
nlohmann::json OptionalJson(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// `json`, indented by one, atomically.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& json);

// Parses `path`; throws InputError "<what> '<path>': cannot open" or "...: not valid JSON: ...".
nlohmann::json ReadJsonFile(const std::filesystem::path& path, const std::string& what);

}  // namespace decant
