// What the kernel was built from (identity.cpp), for the module's attributes (bindings.cpp).
#pragma once

namespace wbc::identity {

const char* source_sha256();    // the SHA-256 of the sources (toolchain.source_digest)
const char* instruction_set();  // "baseline" or "native"
const char* compiler();         // the toolchain family: gnu, clang or zig

}  // namespace wbc::identity
