// The region codes of a container region map: a CV_8UC1 image in RGB pixels that says what each
// pixel sees of the target container (perception::LocateResult::regions, the simulator's
// truth_regions.png). Defined once, here, for every module that writes or reads such a map.
#pragma once

namespace decant::sensors {

inline constexpr unsigned char kRegionInner = 255;  // sees into the container
inline constexpr unsigned char kRegionOuter = 128;  // sees the container's outside
inline constexpr unsigned char kRegionNone = 0;     // sees something else

}  // namespace decant::sensors
