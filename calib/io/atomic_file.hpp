#pragma once
// Replacing a file so that a reader sees either the old or the new version, whole, even if the
// writer is killed: temporary file in the same directory, write, fsync, rename over the target,
// fsync the directory (docs/output-format.md).
#include <filesystem>
#include <string_view>

namespace spancal {

// Prefix of temporary files; removeStaleTemporaries() deletes files with it.
inline constexpr std::string_view kAtomicTempPrefix = ".spancal-tmp-";

// Throws InputError naming the file and the failing call; the target is untouched then.
void writeFileAtomically(const std::filesystem::path& target, std::string_view content,
                         unsigned mode = 0644);

// Removes temporaries left by a writer killed mid-write; returns how many it removed.
int removeStaleTemporaries(const std::filesystem::path& dir);

}  // namespace spancal
