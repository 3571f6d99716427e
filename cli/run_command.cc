#include "cli/run_command.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/check_command.h"
#include "cli/exit_codes.h"
#include "cli/progress_recorder.h"
#include "lang/checker.h"
#include "lang/loader.h"
#include "runtime/csv_recorder.h"
#include "runtime/engine.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"
#include "stdlib/register.h"

namespace hcc::cli {

namespace {

void report(const runtime::RunError& e, lang::Diagnostics& diags, std::ostream& err) {
  lang::Diagnostic* d = nullptr;
  if (e.where().valid()) {
    d = diags.error(e.where(), e.what());
    for (const auto& [r, text] : e.notes) {
      if (r.valid()) lang::Diagnostics::note(d, r, text);
    }
    diags.print(err);
  } else {
    err << "hcc: error: " << e.what() << "\n";
  }
}

bool parse_params(const std::vector<std::string>& in, std::map<std::string, double>& out,
                  std::ostream& err) {
  for (const auto& p : in) {
    auto eq = p.find('=');
    char* end = nullptr;
    double v = eq == std::string::npos ? 0.0 : std::strtod(p.c_str() + eq + 1, &end);
    if (eq == std::string::npos || eq == 0 || end == p.c_str() + eq + 1 || *end != '\0') {
      err << fmt::format("hcc: error: --param '{}': expected path=number, e.g. b.h0=2.5\n", p);
      return false;
    }
    out[p.substr(0, eq)] = v;
  }
  return true;
}

}  // namespace

int run_model(const RunOptions& o, std::ostream& out, std::ostream& err) {
  if (!(o.until > 0.0)) {
    err << "hcc: error: --until must be a positive time\n";
    return kExitUsage;
  }
  double dt = o.dt > 0.0 ? o.dt : o.until / 100.0;
  std::map<std::string, double> overrides;
  if (!parse_params(o.params, overrides, err)) return kExitUsage;

  runtime::NativeRegistry registry;
  stdlib::register_all(registry);
  lang::NativeDecls natives = registry.declarations();
  lang::DiskFileSource disk;
  lang::LoadOptions load;
  load.search_path = import_search_path(o.include_dirs);
  lang::SourceManager sources;
  lang::Diagnostics diags(sources, o.max_errors);
  lang::Compilation comp;
  if (!lang::load_program(o.file, disk, load, sources, diags, comp)) {
    err << fmt::format("hcc: error: cannot read '{}': no such file or not a regular file\n",
                       o.file);
    return kExitUsage;
  }
  lang::CheckResult checked;
  if (!diags.has_errors()) checked = lang::check(comp, natives, diags);
  if (diags.has_errors()) {
    diags.print(err);
    err << fmt::format("{}: {} error{}\n", o.file, diags.error_count(),
                       diags.error_count() == 1 ? "" : "s");
    return kExitModelError;
  }

  runtime::Model model;
  try {
    model = runtime::instantiate(comp, checked, overrides, &registry);
  } catch (const runtime::RunError& e) {
    report(e, diags, err);
    return kExitModelError;
  }

  std::string out_path = o.out;
  if (out_path.empty()) out_path = std::filesystem::path(o.file).stem().string() + ".csv";
  std::ofstream csv_file;
  std::ostream* csv = &out;
  if (out_path != "-") {
    csv_file.open(out_path);
    if (!csv_file) {
      err << fmt::format("hcc: error: cannot write '{}'\n", out_path);
      return kExitUsage;
    }
    csv = &csv_file;
  }
  std::ofstream events_file;
  if (!o.events.empty()) {
    events_file.open(o.events);
    if (!events_file) {
      err << fmt::format("hcc: error: cannot write '{}'\n", o.events);
      return kExitUsage;
    }
  }
  runtime::CsvRecorder recorder(*csv, o.events.empty() ? nullptr : &events_file, o.record);
  runtime::EngineOptions eo;
  eo.t_end = o.until;
  eo.dt = dt;
  eo.rtol = o.rtol;
  eo.atol = o.atol;
  eo.zeno_points = o.zeno_points;
  eo.zeno_window = o.zeno_window;
  ProgressRecorder progress(recorder, o.until);
  runtime::Engine engine(model, registry, eo, progress, out);
  int code = kExitOk;
  try {
    engine.run();
  } catch (const runtime::RunError& e) {
    progress.end();
    report(e, diags, err);
    err << fmt::format("hcc: the run stopped at t = {}; the output up to there is in {}\n",
                       engine.time(), out_path == "-" ? "standard output" : out_path);
    code = kExitRunFailure;
  } catch (const std::exception& e) {
    progress.end();
    err << fmt::format("hcc: error: at t = {}: {}\n", engine.time(), e.what());
    err << fmt::format("hcc: the run stopped; the output up to there is in {}\n",
                       out_path == "-" ? "standard output" : out_path);
    code = kExitRunFailure;
  }
  if (o.stats) {
    const auto& s = engine.stats();
    err << fmt::format(
        "hcc: {} point phases, {} intervals, {} modes compiled, {} IDA steps, {} "
        "residual evaluations\n",
        s.point_phases, s.intervals, s.modes_compiled, s.ida_steps, s.residual_evals);
  }
  return code;
}

}  // namespace hcc::cli
