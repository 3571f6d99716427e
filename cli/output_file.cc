#include "cli/output_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hcc::cli {

OutputFile::~OutputFile() {
  flush_out();
  if (own_fd_ && fd_ >= 0) ::close(fd_);
}

bool OutputFile::open(const std::string& path, std::string& error) {
  if (path == "-") return adopt(STDOUT_FILENO, "standard output", error);
  path_ = name_ = path;
  // O_EXCL first, to know whether the file is new (and may be removed on a later failure).
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ >= 0) {
    created_ = true;
  } else if (errno == EEXIST) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  }
  if (fd_ < 0 || ::fstat(fd_, &st_) != 0) {
    error = "cannot write '" + path + "': " + std::strerror(errno);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    return false;
  }
  own_fd_ = true;
  return true;
}

bool OutputFile::adopt(int fd, const std::string& name, std::string& error) {
  name_ = name;
  if (::fstat(fd, &st_) != 0) {
    error = "cannot write " + name + ": " + std::strerror(errno);
    return false;
  }
  fd_ = fd;
  return true;
}

bool OutputFile::truncate(std::string& error) {
  if (!own_fd_ || !regular()) return true;
  if (::ftruncate(fd_, 0) != 0) {
    error = "cannot write '" + path_ + "': " + std::strerror(errno);
    return false;
  }
  return true;
}

void OutputFile::remove_if_created() {
  if (created_) ::unlink(path_.c_str());
  created_ = false;
}

bool OutputFile::write_locked() {
  if (errno_ != 0) return false;
  if (fd_ < 0) return buf_.empty();
  off_t start = regular() ? ::lseek(fd_, 0, SEEK_CUR) : -1;
  size_t done = 0;
  while (done < buf_.size()) {
    ssize_t w = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      errno_ = w < 0 ? errno : EIO;
      // Keep whole lines only: cut a partly written line off the end of a regular file.
      if (start >= 0 && done > 0) {
        size_t keep = buf_.rfind('\n', done - 1);
        keep = keep == std::string::npos ? 0 : keep + 1;
        if (keep < done) (void)!::ftruncate(fd_, start + static_cast<off_t>(keep));
      }
      buf_.clear();
      return false;
    }
    done += static_cast<size_t>(w);
  }
  buf_.clear();
  return true;
}

std::streamsize OutputFile::xsputn(const char* s, std::streamsize n) {
  std::lock_guard lock(mu_);
  if (errno_ != 0) return 0;
  buf_.append(s, static_cast<size_t>(n));
  if (buf_.size() >= kWriteBlock && !write_locked()) return 0;
  return n;
}

OutputFile::int_type OutputFile::overflow(int_type c) {
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  char ch = traits_type::to_char_type(c);
  return xsputn(&ch, 1) == 1 ? c : traits_type::eof();
}

int OutputFile::sync() { return flush_out() ? 0 : -1; }

bool OutputFile::flush_out() {
  std::lock_guard lock(mu_);
  return write_locked();
}

bool OutputFile::failed() const {
  std::lock_guard lock(mu_);
  return errno_ != 0;
}

std::string OutputFile::error() const {
  std::lock_guard lock(mu_);
  return "cannot write " + quoted_name() + ": " + std::strerror(errno_);
}

Flusher::Flusher(std::vector<OutputFile*> outputs) : outputs_(std::move(outputs)) {
  // The thread inherits the signal mask: block everything while starting it, so SIGINT and
  // friends are delivered to the main thread (whose handler sets the flag it checks).
  sigset_t all, old;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, &old);
  thread_ = std::thread([this] {
    std::unique_lock lock(mu_);
    while (!cv_.wait_for(lock, kFlushInterval, [this] { return stop_; })) {
      for (auto* o : outputs_) o->flush_out();
    }
  });
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
}

Flusher::~Flusher() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

}  // namespace hcc::cli
