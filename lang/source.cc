#include "lang/source.h"

namespace hcc::lang {

int SourceManager::add(std::string name, std::string text) {
  File f;
  f.name = std::move(name);
  f.text = std::move(text);
  f.line_starts.push_back(0);
  for (size_t i = 0; i < f.text.size(); ++i) {
    if (f.text[i] == '\n') f.line_starts.push_back(i + 1);
  }
  files_.push_back(std::move(f));
  return static_cast<int>(files_.size()) - 1;
}

std::string_view SourceManager::line_text(int file, int line) const {
  if (file < 0 || file >= file_count()) return {};
  const File& f = files_[static_cast<size_t>(file)];
  if (line < 1 || static_cast<size_t>(line) > f.line_starts.size()) return {};
  size_t start = f.line_starts[static_cast<size_t>(line - 1)];
  size_t end = f.text.find('\n', start);
  if (end == std::string::npos) end = f.text.size();
  std::string_view v(f.text.data() + start, end - start);
  if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
  return v;
}

int SourceManager::line_count(int file) const {
  return static_cast<int>(files_.at(static_cast<size_t>(file)).line_starts.size());
}

}  // namespace hcc::lang
