#pragma once
// Atomic file output: the content goes to a temporary file beside the target, is flushed to
// disk, and only then renamed over it. A failed write (disk full, say) leaves any earlier
// file intact and no temporary behind. A new file gets the umask's mode, a replaced one keeps
// its mode, and a symlink is written through, to the file it points at.
#include <cstdio>
#include <functional>
#include <string>

#include "base/status.hpp"

namespace sf {

// The file that writing `path` replaces: path itself, or the end of the chain of symlinks it
// starts (relative links resolved from the link's own directory), whether or not it exists.
std::string output_target(const std::string& path);

// "cannot write <what> <path> (-> <target>): ", paths escaped, the arrow only when a symlink
// leads elsewhere: how every failure to write an output starts.
std::string cannot_write_prefix(const char* what, const std::string& path, const std::string& target);

// writer returns false on a failed write; errno then tells why. what names the kind of file
// in messages ("mesh", "trajectory"). On failure, error is one line naming the path.
bool write_file_atomic(const std::string& path, const char* what, const std::function<bool(std::FILE*)>& writer,
                       std::string& error);

// Where the output of a run that failed goes: "scan.ply" becomes "scan.partial.ply" and "dump"
// "dump.partial", so that what was made is kept but never taken for, or written over, a
// complete one.
std::string partial_path(const std::string& path);

// Creates dir and its parents when missing, as an output directory must exist before a write.
// what names it in the one-line error ("--mesh-dir").
Status create_output_directory(const std::string& dir, const char* what);

}  // namespace sf
