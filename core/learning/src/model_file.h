// model.json of a model directory, as every network's Load reads it before its weights; with the
// configurations' JSON, this is the part of the learning module that does not need libtorch
// (decant_learning_config: the fuzz targets link it alone).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace decant::learning {

// DIR/model.json: a JSON object whose 'kind' is the string `kind` and whose integer
// 'format_version' is the one this Decant reads. Throws InputError naming the file and the
// field otherwise (and "not a model directory" when there is no model.json).
nlohmann::json ReadModelJson(const std::filesystem::path& dir, const std::string& kind);

// A volume model's 'confusion' counts (classes x classes, finite, >= 0); empty when it has none.
std::vector<std::vector<double>> ReadConfusion(const nlohmann::json& model, int classes,
                                               const std::string& where);

// The bytes of `weights`, read once, for libtorch to load from memory. Throws InputError naming
// the file unless it is a whole archive as torch::save writes it:
// a zip whose entries are stored or deflated, each where the central directory says and with the
// CRC-32 it records (deflated ones are inflated to check it). libtorch's reader checks none of this
// and crashed (SIGSEGV) on a weights file with one bit flipped (fuzz_weights), so a truncated
// download or a flipped bit on disk is refused here first. The file is then as trusted as the
// program: a crafted one whose CRCs agree is libtorch's to read (PyTorch says the same of
// torch.load).
std::string ReadWeightsArchive(const std::filesystem::path& weights);

}  // namespace decant::learning
