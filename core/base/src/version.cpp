#include "decant/base/version.h"

namespace decant {

const char* SoftwareVersion() {
  return "decant " DECANT_VERSION;
}

}  // namespace decant
