#pragma once
// Reading an input file that a person named (session.json, intrinsics, images, the
// configuration) without trusting it: a FIFO, a device or a directory is refused instead of
// read (opening a FIFO for reading would block until a writer appears, reading it would never
// end), a symlink loop is named as such, and a file larger than the caller's limit is refused
// before it is read. Every error is an InputError naming the file. docs/reliability.md.
#include <cstddef>
#include <filesystem>
#include <string>

namespace spancal {

// Limits on what the loaders accept (docs/reliability.md says why these numbers).
inline constexpr std::size_t kMaxJsonFileBytes = 64u << 20;    // session.json, extrinsics
inline constexpr std::size_t kMaxTextFileBytes = 4u << 20;     // intrinsics, configuration
inline constexpr std::size_t kMaxImageFileBytes = 512u << 20;  // one encoded image
inline constexpr int kMaxImageSide = 32768;                    // px, width or height
inline constexpr int kMaxJsonDepth = 64;                       // nesting of a JSON document

// The whole content of a regular file of at most max_bytes. `what` says what the file is
// for messages ("session file", "image"). Throws InputError naming the file.
std::string readInputFile(const std::filesystem::path& file, std::size_t max_bytes,
                          const std::string& what);

}  // namespace spancal
