// A pour several tests open, made once by ctest for all of them (a fixture) and copied by each.
#pragma once

#include <filesystem>

namespace decant::testing {

// The pour the GUI's tests open (the scene view, the labels panel's jobs and tools): 9 s of the
// scripted pour of 400 ml into the tan mug, seed 3, with the thermal labeller's labels where
// `labelled`. ctest makes it once for them (the shared_pours fixture, tests/ui/CMakeLists.txt,
// which names its folder in DECANT_SHARED_POURS) and each test gets a copy of its own in `dir`;
// a test run without that variable records it there itself. Throws where the variable names a
// folder the fixture did not finish. Returns the ml that reached the target.
double SharedPour(const std::filesystem::path& dir, bool labelled);
// Makes the shared pours in `folder` (emptied first), and last the mark that they are complete:
// the fixture's setup.
void MakeSharedPours(const std::filesystem::path& folder);

}  // namespace decant::testing
