// Source files and locations.
//
// Every token, AST node and (later) flattened equation carries a SourceRange, so a
// failure found deep in the solver can still point at the model text that caused it.
// A SourceManager owns the text of every loaded file; a location is a file id plus a
// 1-based line and column (columns count bytes, tabs are one column).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hcc::lang {

/// A position in a loaded file: 1-based line and column.
struct SourcePos {
  int line = 1;
  int column = 1;
};

/// A half-open range [begin, end) within one file. `file` indexes SourceManager.
struct SourceRange {
  int file = -1;
  SourcePos begin;
  SourcePos end;
  bool valid() const { return file >= 0; }
};

/// Owns the text of every file read during one compilation.
class SourceManager {
 public:
  /// Adds a file's text and returns its id. `name` is what diagnostics print.
  int add(std::string name, std::string text);
  const std::string& name(int file) const { return files_.at(static_cast<size_t>(file)).name; }
  const std::string& text(int file) const { return files_.at(static_cast<size_t>(file)).text; }
  /// The text of line `line` (1-based) of `file`, without its newline; empty if out of range.
  std::string_view line_text(int file, int line) const;
  int line_count(int file) const;
  int file_count() const { return static_cast<int>(files_.size()); }

 private:
  struct File {
    std::string name;
    std::string text;
    std::vector<size_t> line_starts;
  };
  std::vector<File> files_;
};

}  // namespace hcc::lang
