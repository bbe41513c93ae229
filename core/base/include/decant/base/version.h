// Decant's version, as recorded in everything it writes (sequence meta, calibrations).
#pragma once

namespace decant {

const char* SoftwareVersion();

}  // namespace decant
