#include "cli/check_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <ostream>
#include <string_view>

#include "cli/exit_codes.h"
#include "lang/ast_dump.h"
#include "lang/checker.h"
#include "lang/loader.h"
#include "runtime/native_registry.h"
#include "stdlib/register.h"

#ifndef HCC_LIBRARY_DIR
#define HCC_LIBRARY_DIR ""
#endif

namespace hcc::cli {

std::vector<std::string> import_search_path(const std::vector<std::string>& include_dirs) {
  std::vector<std::string> path = include_dirs;
  if (const char* env = std::getenv("HCC_PATH")) {
    std::string s(env);
    size_t start = 0;
    while (start <= s.size()) {
      size_t end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      if (end > start) path.push_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  if (std::string(HCC_LIBRARY_DIR).size() > 0) path.emplace_back(HCC_LIBRARY_DIR);
  return path;
}

CheckedProgram::CheckedProgram(int max_errors) : diags(sources, max_errors) {
  stdlib::register_all(registry);
  natives = registry.declarations();
}

std::string model_display_name(const std::string& file) {
  return file == kStdinFile ? std::string(kStdinName) : file;
}

bool CheckedProgram::set_warnings(const std::vector<std::string>& values, std::ostream& err) {
  for (const auto& v : values) {
    std::optional<lang::Warning> w;
    if (v.rfind("no-", 0) == 0) w = lang::warning_by_name(std::string_view(v).substr(3));
    if (!w) {
      err << fmt::format(
          "hcc: error: unknown warning option '-W{}': write -Wno-<name>, where the "
          "names are {}\n",
          v, lang::warning_names());
      return false;
    }
    diags.disable(*w);
  }
  return true;
}

bool CheckedProgram::load(const std::string& file, const std::vector<std::string>& include_dirs,
                          std::ostream& err) {
  lang::DiskFileSource disk;
  lang::LoadOptions options;
  options.search_path = import_search_path(include_dirs);
  if (file == kStdinFile) {
    // The model comes from a pipe or a redirect: same size limit, imports relative to the
    // working directory (the folder of `<stdin>` is empty).
    lang::ReadResult r = lang::read_descriptor(0, options.max_file_bytes);
    if (r.status == lang::ReadResult::Status::kError) {
      err << fmt::format("hcc: error: cannot read the model from standard input: {}\n", r.error);
      return false;
    }
    if (r.status == lang::ReadResult::Status::kTooLarge) {
      lang::load_too_large(std::string(kStdinName), r.size, options, sources, diags, comp);
      return true;
    }
    lang::load_program_text(std::string(kStdinName), std::move(r.text), disk, options, sources,
                            diags, comp);
  } else {
    std::string why;
    if (!lang::load_program(file, disk, options, sources, diags, comp, &why)) {
      err << fmt::format("hcc: error: cannot read '{}': {}\n", file, why);
      return false;
    }
  }
  if (!diags.has_errors()) checked = lang::check(comp, natives, diags);
  return true;
}

bool CheckedProgram::print_diagnostics(const std::string& file, std::ostream& err) const {
  diags.print(err);
  if (!diags.has_errors()) return false;
  err << fmt::format("{}: {} error{}\n", model_display_name(file), diags.error_count(),
                     diags.error_count() == 1 ? "" : "s");
  return true;
}

int run_check(const CheckOptions& options, std::ostream& out, std::ostream& err) {
  int exit_code = kExitOk;
  if (std::count(options.files.begin(), options.files.end(), kStdinFile) > 1) {
    err << "hcc: error: '-' (standard input) can be given only once\n";
    return kExitUsage;
  }
  for (const auto& file : options.files) {
    CheckedProgram program(options.max_errors);
    if (!program.set_warnings(options.warnings, err)) return kExitUsage;
    if (!program.load(file, options.include_dirs, err)) {
      if (exit_code == kExitOk) exit_code = kExitUsage;
      continue;
    }
    bool failed = program.print_diagnostics(file, err);
    if (options.dump_ast && !program.comp.programs.empty()) {
      out << lang::dump(program.comp.programs.back());
    }
    if (failed) {
      exit_code = kExitModelError;
    } else if (!options.quiet) {
      out << fmt::format("{}: ok\n", model_display_name(file));
    }
  }
  return exit_code;
}

}  // namespace hcc::cli
