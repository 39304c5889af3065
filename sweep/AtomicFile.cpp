#include "AtomicFile.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <system_error>

namespace segsweep {

namespace fs = std::filesystem;

void sync_to_disk(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) throw fs::filesystem_error("cannot open to sync", path, std::error_code(errno, std::generic_category()));
  const int result = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (result != 0) throw fs::filesystem_error("fsync failed", path, std::error_code(error, std::generic_category()));
}

void commit_file(const fs::path& temporary, const fs::path& file) {
  sync_to_disk(temporary, O_RDONLY);
  fs::rename(temporary, file);
  sync_to_disk(file.has_parent_path() ? file.parent_path() : fs::path("."), O_RDONLY | O_DIRECTORY);
}

void write_file_atomically(const fs::path& file, const std::string& text) {
  if (file.has_parent_path()) fs::create_directories(file.parent_path());
  const fs::path temporary = fs::path(file) += ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) throw fs::filesystem_error("cannot write", temporary, std::error_code(errno, std::generic_category()));
  }
  commit_file(temporary, file);
}

}  // namespace segsweep
