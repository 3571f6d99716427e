#include "cli/run_command.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/check_command.h"
#include "cli/exit_codes.h"
#include "cli/progress_recorder.h"
#include "runtime/csv_recorder.h"
#include "runtime/engine.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"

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

  CheckedProgram program(o.max_errors);
  if (!program.load(o.file, o.include_dirs, err)) return kExitUsage;
  if (program.print_diagnostics(o.file, err)) return kExitModelError;
  auto& registry = program.registry;
  auto& diags = program.diags;

  runtime::Model model;
  try {
    model = runtime::instantiate(program.comp, program.checked, overrides, &registry);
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
        "hcc: {} point phases ({} attempts), {} intervals, {} modes compiled, {} IDA steps, {} "
        "residual evaluations\n",
        s.point_phases, s.instant_attempts, s.intervals, s.modes_compiled, s.ida_steps,
        s.residual_evals);
  }
  return code;
}

}  // namespace hcc::cli
