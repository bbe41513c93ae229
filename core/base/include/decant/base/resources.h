// Finds Decant's shipped resources (container definitions, default configuration).
#pragma once

#include <filesystem>

namespace decant {

// The resource directory, the first of: $DECANT_RESOURCES; `<exe>/../share/decant/resources`
// (an installed tree); the source tree's `resources/` this binary was built from.
// Throws InputError when none of them exists.
std::filesystem::path FindResourceDir();

}  // namespace decant
