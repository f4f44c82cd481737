#pragma once

/// Whole-file reading and atomic writing. Results are written to a temporary file in the
/// target's directory and renamed over the target, so a reader (or a crash) never sees a
/// half-written file and an existing file is only replaced by a complete one.

#include <string>

namespace oat {

/// Returns the contents of `path`; throws Error naming the path if it cannot be read.
std::string ReadFile(const std::string& path);

/// Atomically replaces `path` with `contents` (temporary file + fsync + rename). Creates
/// missing parent directories. Throws Error naming the path on failure, leaving any
/// previous file at `path` untouched.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace oat
