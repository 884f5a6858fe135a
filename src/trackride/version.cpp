#include "trackride/version.hpp"

namespace trackride {

const char* version() { return TRACKRIDE_VERSION; }

}  // namespace trackride
