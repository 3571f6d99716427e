// Loading a program: the main file and, transitively, everything it imports.
//
// `import "rovers/marsokhod.hcc";` is looked up relative to the importing file, then in
// each search directory in order (the CLI adds -I folders, $HCC_PATH and the installed
// library). Each file is parsed once however often it is imported; an import cycle is an
// error that shows the chain. Reading goes through FileSource so tests and the fuzzer can
// load from memory.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lang/ast.h"
#include "lang/diagnostics.h"

namespace hcc::lang {

/// Where file text comes from.
class FileSource {
 public:
  virtual ~FileSource() = default;
  /// The text at `path`, or nullopt if it cannot be read.
  virtual std::optional<std::string> read(const std::string& path) = 0;
  /// A canonical key for `path` (so "a/../b.hcc" and "b.hcc" are one file).
  virtual std::string canonical(const std::string& path) = 0;
  virtual bool exists(const std::string& path) = 0;
};

/// The real file system.
class DiskFileSource : public FileSource {
 public:
  std::optional<std::string> read(const std::string& path) override;
  std::string canonical(const std::string& path) override;
  bool exists(const std::string& path) override;
};

/// An in-memory set of files (tests, fuzzing).
class MemoryFileSource : public FileSource {
 public:
  void add(std::string path, std::string text) { files_[std::move(path)] = std::move(text); }
  std::optional<std::string> read(const std::string& path) override;
  std::string canonical(const std::string& path) override;
  bool exists(const std::string& path) override { return files_.count(canonical(path)) > 0; }

 private:
  std::map<std::string, std::string> files_;
};

/// Every file of one program, parsed, in dependency order (imports before importers).
struct Compilation {
  std::vector<Program> programs;
  int main_file = -1;  // file id of the main file in the SourceManager
};

struct LoadOptions {
  std::vector<std::string> search_path;
  size_t max_file_bytes = 64u << 20;  // larger files are refused with a diagnostic
};

/// Loads `main_path` and its imports into `sources`, reporting problems to `diags`.
/// Returns false if the main file itself could not be read (a usage error, not a model
/// error); import problems are model errors in `diags`.
bool load_program(const std::string& main_path, FileSource& fs, const LoadOptions& options,
                  SourceManager& sources, Diagnostics& diags, Compilation& out);

/// Loads a program whose main text is given directly (named `name` in diagnostics).
void load_program_text(const std::string& name, std::string text, FileSource& fs,
                       const LoadOptions& options, SourceManager& sources, Diagnostics& diags,
                       Compilation& out);

}  // namespace hcc::lang
