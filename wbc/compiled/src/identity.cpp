// The only unit compiled with the sources' digest (wbc/compiled/toolchain.py, IDENTITY_UNIT):
// the other units' command lines do not change with the sources, so that after a change ccache
// recompiles the changed units and this one, which has nothing else to compile.
#include "identity.hpp"

namespace wbc::identity {

const char* source_sha256() { return WBC_KERNEL_SOURCE_SHA256; }
const char* instruction_set() { return WBC_KERNEL_INSTRUCTION_SET; }
const char* compiler() { return WBC_KERNEL_COMPILER; }

}  // namespace wbc::identity
