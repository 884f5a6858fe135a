// The program's version (CMake's project version), for fingerprints and outputs.
#pragma once

namespace trackride {

const char* version();

}  // namespace trackride
