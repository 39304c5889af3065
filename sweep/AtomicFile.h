#pragma once
// Files replaced whole: a crash at any instant leaves the old version or the
// new one, never a mixture. H5Fclose, close and rename only hand data to the
// operating system; fsync makes a version survive before the next relies on it.

#include <filesystem>
#include <string>

namespace segsweep {

// fsync of a file (flags O_RDONLY) or a folder (O_RDONLY | O_DIRECTORY).
void sync_to_disk(const std::filesystem::path& path, int flags);

// Syncs a completely written `temporary`, renames it over `file`, syncs the folder.
void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& file);

// Writes text to <file>.tmp, then commit_file.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace segsweep
