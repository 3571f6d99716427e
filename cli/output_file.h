// The outputs of `hcc run` (the CSV, the events log, the print lines): each a file or a
// standard stream (`-`), written through one in-memory buffer that takes whole rows.
//
// Design: a std::streambuf over a POSIX descriptor rather than an std::ofstream, for three
// reasons. A failed write keeps its errno, so the message can say why ("No space left on
// device"); the file is opened without truncation, so every output can be opened and
// checked before any is emptied, and its device and inode compared with the inputs'; and
// a background `Flusher` can write the buffer out every kFlushInterval under the same
// mutex, so rows reach the file promptly even when the run then hangs in the solver.
// When a write fails part-way through a regular file, the file is cut back to its last
// complete line: what stays is whole rows.
#pragma once

#include <sys/stat.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <streambuf>
#include <string>
#include <thread>
#include <vector>

namespace hcc::cli {

/// How often buffered output is written out at the latest: often enough that a run that
/// stops making progress has its rows on disk within a blink, rarely enough that a fast
/// run still writes in large blocks.
inline constexpr std::chrono::milliseconds kFlushInterval{200};
/// Buffered bytes that trigger a write at once (a fast run writes in blocks of this size).
inline constexpr size_t kWriteBlock = 64 * 1024;

class OutputFile : public std::streambuf {
 public:
  OutputFile() = default;
  ~OutputFile() override;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// Opens `path` for writing without truncating it ('-' is standard output). False, with
  /// `error` set ("cannot write 'x': Permission denied"), if it cannot be opened.
  bool open(const std::string& path, std::string& error);
  /// Writes to an already open standard descriptor (1 or 2), named `name` in messages.
  bool adopt(int fd, const std::string& name, std::string& error);
  /// Empties a regular file that was opened (call once every output is open).
  bool truncate(std::string& error);
  /// Removes the file if `open` created it (when a later output cannot be opened).
  void remove_if_created();

  /// Writes out what is buffered. False after a write failure.
  bool flush_out();
  bool failed() const;
  /// "cannot write 'ball.csv': No space left on device"
  std::string error() const;
  /// How messages name this output: the path, or "standard output".
  const std::string& name() const { return name_; }
  /// The path in quotes, or "standard output" (as it stands in a sentence).
  std::string quoted_name() const { return path_.empty() ? name_ : "'" + name_ + "'"; }
  bool is_open() const { return fd_ >= 0; }
  /// The device and inode of what is open; `regular()` for a regular file.
  const struct stat& identity() const { return st_; }
  bool regular() const { return S_ISREG(st_.st_mode); }

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override;
  int_type overflow(int_type c) override;
  int sync() override;

 private:
  bool write_locked();  // mu_ held

  mutable std::mutex mu_;
  std::string buf_;
  int fd_ = -1;
  bool own_fd_ = false;
  bool created_ = false;
  int errno_ = 0;
  std::string path_, name_;
  struct stat st_ {};
};

/// Writes out the given outputs every kFlushInterval from a thread of its own (with the
/// signals blocked, so they reach the main thread); stops and joins when destroyed.
class Flusher {
 public:
  explicit Flusher(std::vector<OutputFile*> outputs);
  ~Flusher();
  Flusher(const Flusher&) = delete;
  Flusher& operator=(const Flusher&) = delete;

 private:
  std::vector<OutputFile*> outputs_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace hcc::cli
