#include "lang/loader.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "lang/parser.h"

namespace hcc::lang {

namespace fs = std::filesystem;

std::optional<std::string> DiskFileSource::read(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string DiskFileSource::canonical(const std::string& path) {
  std::error_code ec;
  auto p = fs::weakly_canonical(fs::path(path), ec);
  return ec ? fs::path(path).lexically_normal().string() : p.string();
}

bool DiskFileSource::exists(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::optional<std::string> MemoryFileSource::read(const std::string& path) {
  auto it = files_.find(canonical(path));
  if (it == files_.end()) return std::nullopt;
  return it->second;
}

std::string MemoryFileSource::canonical(const std::string& path) {
  return fs::path(path).lexically_normal().string();
}

namespace {

class Loader {
 public:
  Loader(FileSource& fs, const LoadOptions& o, SourceManager& s, Diagnostics& d, Compilation& c)
      : fs_(fs), options_(o), sources_(s), diags_(d), out_(c) {}

  // Parses a file's text and then its imports, depth first; appends it after them.
  void load(const std::string& key, const std::string& display, std::string text) {
    if (text.size() > options_.max_file_bytes) {
      int id = sources_.add(display, "");
      diags_.error({id, {1, 1}, {1, 1}}, fmt::format("file too large ({} bytes; the limit is {})",
                                                     text.size(), options_.max_file_bytes));
      if (out_.main_file < 0) out_.main_file = id;
      return;
    }
    int id = sources_.add(display, std::move(text));
    if (out_.main_file < 0) out_.main_file = id;
    state_[key] = kLoading;
    stack_.push_back(display);
    Program prog = parse(sources_, id, diags_);
    for (const auto& item : prog.items) {
      if (item->kind == NodeKind::kImport) import(*item, id);
    }
    stack_.pop_back();
    state_[key] = kDone;
    out_.programs.push_back(std::move(prog));
  }

 private:
  enum State { kLoading, kDone };

  void import(const Node& imp, int from_file) {
    if (diags_.at_limit()) return;
    fs::path base = fs::path(sources_.name(from_file)).parent_path();
    std::vector<std::string> tried;
    std::string found;
    auto try_path = [&](const fs::path& p) {
      std::string s = p.lexically_normal().string();
      tried.push_back(s);
      if (found.empty() && fs_.exists(s)) found = s;
    };
    fs::path rel(imp.name);
    if (rel.is_absolute()) {
      try_path(rel);
    } else {
      try_path(base / rel);
      for (const auto& dir : options_.search_path) try_path(fs::path(dir) / rel);
    }
    if (imp.name.empty()) {
      diags_.error(imp.name_range, "import needs a file name");
      return;
    }
    if (found.empty()) {
      std::string where;
      for (const auto& t : tried) where += (where.empty() ? "" : ", ") + t;
      diags_.error(imp.name_range, fmt::format("cannot find imported file \"{}\" (looked for: {})",
                                               imp.name, where));
      return;
    }
    std::string key = fs_.canonical(found);
    auto it = state_.find(key);
    if (it != state_.end()) {
      if (it->second == kLoading) {
        std::string chain;
        bool on = false;
        for (const auto& s : stack_) {
          if (fs_.canonical(s) == key) on = true;
          if (on) chain += s + " -> ";
        }
        diags_.error(imp.name_range, fmt::format("import cycle: {}{}", chain, found));
      }
      return;  // already loaded: imports are loaded once
    }
    auto text = fs_.read(found);
    if (!text) {
      diags_.error(imp.name_range, fmt::format("cannot read imported file \"{}\"", found));
      return;
    }
    load(key, found, std::move(*text));
  }

  FileSource& fs_;
  const LoadOptions& options_;
  SourceManager& sources_;
  Diagnostics& diags_;
  Compilation& out_;
  std::map<std::string, State> state_;
  std::vector<std::string> stack_;
};

}  // namespace

bool load_program(const std::string& main_path, FileSource& fs, const LoadOptions& options,
                  SourceManager& sources, Diagnostics& diags, Compilation& out) {
  auto text = fs.read(main_path);
  if (!text) return false;
  Loader(fs, options, sources, diags, out)
      .load(fs.canonical(main_path), main_path, std::move(*text));
  return true;
}

void load_program_text(const std::string& name, std::string text, FileSource& fs,
                       const LoadOptions& options, SourceManager& sources, Diagnostics& diags,
                       Compilation& out) {
  Loader(fs, options, sources, diags, out).load(fs.canonical(name), name, std::move(text));
}

}  // namespace hcc::lang
