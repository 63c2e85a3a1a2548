#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "io/error.h"

namespace keyfit {
namespace {

// A new file next to `path` (O_EXCL: never one that exists), mode 0666 less the umask.
int CreateTemporary(const std::string& path, std::string* tmp) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    *tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    const int fd = ::open(tmp->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

// Writes and syncs a temporary for `path`; returns its name. Throws IoError.
std::string WriteTemporary(const std::string& path, std::string_view contents,
                           const std::vector<std::string>& inputs) {
  CheckNotAnInput(path, inputs);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path + ": is a directory");
  std::string tmp;
  const int fd = CreateTemporary(path, &tmp);
  if (fd < 0) throw IoError(path + ": cannot create a temporary file: " + std::strerror(errno));
  const char* p = contents.data();
  std::size_t left = contents.size();
  int failed = 0;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      failed = errno;
      break;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (!failed && ::fsync(fd) != 0) failed = errno;
  if (::close(fd) != 0 && !failed) failed = errno;
  if (failed) {
    ::unlink(tmp.c_str());
    throw IoError(path + ": cannot write: " + std::strerror(failed));
  }
  return tmp;
}

void Rename(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw IoError(path + ": cannot write: " + std::strerror(err));
  }
}

}  // namespace

void CheckNotAnInput(const std::string& output, const std::vector<std::string>& inputs) {
  std::error_code ec;
  for (const std::string& input : inputs) {
    if (std::filesystem::equivalent(output, input, ec) && !ec)
      throw IoError(output + ": refusing to write over the input file " + input);
  }
}

void WriteFileAtomically(const std::string& path, std::string_view contents,
                         const std::vector<std::string>& inputs,
                         const std::function<void(const std::string& temporary)>& check) {
  const std::string tmp = WriteTemporary(path, contents, inputs);
  if (check) {
    try {
      check(tmp);
    } catch (...) {
      ::unlink(tmp.c_str());
      throw;
    }
  }
  Rename(tmp, path);
}

void WriteFilesAtomically(const std::vector<std::pair<std::string, std::string>>& files,
                          const std::vector<std::string>& inputs) {
  std::vector<std::string> temporaries;
  try {
    for (const auto& [path, contents] : files)
      temporaries.push_back(WriteTemporary(path, contents, inputs));
  } catch (...) {
    for (const std::string& t : temporaries) ::unlink(t.c_str());
    throw;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    try {
      Rename(temporaries[i], files[i].first);
    } catch (...) {
      for (std::size_t k = i + 1; k < files.size(); ++k) ::unlink(temporaries[k].c_str());
      throw;
    }
  }
}

}  // namespace keyfit
