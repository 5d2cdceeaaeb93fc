#include "io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace fs = std::filesystem;

namespace sp::io {

std::string temporaryPathFor(const std::string& path) {
  static std::atomic<unsigned long> counter{0};
  const fs::path p(path);
  std::string name(1, '.');
  name += p.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  name += '.';
  name += std::to_string(counter.fetch_add(1));
  return (p.parent_path() / name).string();
}

bool commitTemporary(const std::string& from, const std::string& to, std::string& error) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    error = "cannot rename " + from + " to " + to + ": " + ec.message();
    fs::remove(from, ec);
    return false;
  }
  return true;
}

bool writeFileAtomically(const std::string& path, std::string_view bytes, std::string& error) {
  const std::string tmp = temporaryPathFor(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    error = "cannot write " + path + ": " + std::strerror(errno);
    return false;
  }
  const auto fail = [&](const char* what) {
    error = std::string("cannot write ") + path + " (" + what + "): " + std::strerror(errno);
    ::close(fd);
    ::unlink(tmp.c_str());
    return false;
  };
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("write");
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) return fail("fsync");
  if (::close(fd) != 0) {
    error = "cannot write " + path + " (close): " + std::strerror(errno);
    ::unlink(tmp.c_str());
    return false;
  }
  return commitTemporary(tmp, path, error);
}

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  std::string error;
  if (!writeFileAtomically(path, bytes, error)) throw std::runtime_error(error);
}

}  // namespace sp::io
