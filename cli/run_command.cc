#include "cli/run_command.h"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/check_command.h"
#include "cli/exit_codes.h"
#include "cli/number_option.h"
#include "cli/output_file.h"
#include "cli/progress_recorder.h"
#include "cli/run_guard.h"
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
    // Only this one: the checker's warnings were printed before the run.
    if (d != nullptr) {
      err << diags.render(*d);
    } else {
      err << "hcc: error: " << e.what() << "\n";
    }
  } else {
    err << "hcc: error: " << e.what() << "\n";
  }
}

// The notes about waits still pending at the end of a run: each names its script line and
// its time. A model that reschedules itself (a periodic sampler) has one pending wait per
// line, so the count stays small; past this many lines only their number is said, so that a
// model with many timed commands after --until does not bury the rest of stderr.
constexpr size_t kMaxPendingNotes = 10;

void report_pending(const std::vector<runtime::PendingWait>& pending, double until,
                    lang::Diagnostics& diags, std::ostream& err) {
  size_t shown = 0;
  for (const auto& p : pending) {
    if (shown == kMaxPendingNotes) break;
    std::string text =
        fmt::format("scheduled for t = {}, after the end of the run (--until {}): it did not run",
                    p.time, until);
    if (p.where.valid()) {
      lang::Diagnostic d{lang::Severity::kNote, p.where, text, {}};
      err << diags.render(d);
    } else {
      err << "hcc: note: a wait " << text << "\n";
    }
    ++shown;
  }
  if (pending.size() > shown) {
    err << fmt::format("hcc: note: and {} more lines with waits after the end of the run\n",
                       pending.size() - shown);
  }
}

bool parse_params(const std::vector<std::string>& in, std::map<std::string, double>& out,
                  std::ostream& err) {
  for (const auto& p : in) {
    auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0) {
      err << fmt::format("hcc: error: --param '{}': expected path=number, e.g. b.h0=2.5\n", p);
      return false;
    }
    std::string why;
    auto v = parse_decimal(std::string_view(p).substr(eq + 1), &why);
    if (!v) {
      err << fmt::format("hcc: error: --param '{}': the value is {}\n", p, why);
      return false;
    }
    out[p.substr(0, eq)] = *v;
  }
  return true;
}

// The output step: --dt, or until / 100 when it is not given.
double output_step(const RunOptions& o) { return o.dt_given ? o.dt : o.until / 100.0; }

// The range rules of the numeric options (their syntax is checked when they are parsed).
bool validate(const RunOptions& o, std::ostream& err) {
  auto fail = [&](const std::string& rule) {
    err << "hcc: error: " << rule << "\n";
    return false;
  };
  if (!(std::isfinite(o.until) && o.until > 0.0)) {
    return fail(fmt::format("--until must be a positive, finite time (got {})", o.until));
  }
  if (o.dt_given && !(std::isfinite(o.dt) && o.dt > 0.0)) {
    return fail(fmt::format("--dt must be a positive, finite step (got {})", o.dt));
  }
  if (!(o.max_rows >= 1.0 && o.max_rows <= kMaxRowsLimit && o.max_rows == std::floor(o.max_rows))) {
    return fail(fmt::format("--max-rows must be a whole number from 1 to {:g} (got {})",
                            kMaxRowsLimit, o.max_rows));
  }
  double dt = output_step(o);
  if (o.until / dt > o.max_rows) {
    return fail(fmt::format(
        "--until {} with --dt {}{} is {:.4g} output rows, more than the cap of {:g}; give a "
        "larger --dt, or raise the cap with --max-rows N",
        o.until, dt, o.dt_given ? "" : " (the default, until / 100)", o.until / dt, o.max_rows));
  }
  if (!(std::isfinite(o.rtol) && (o.rtol == 0.0 || (o.rtol >= kMinRtol && o.rtol <= kMaxRtol)))) {
    return fail(
        fmt::format("--rtol must be 0 or from {:g} to {:g} (got {})", kMinRtol, kMaxRtol, o.rtol));
  }
  if (!(std::isfinite(o.atol) && o.atol >= 0.0)) {
    return fail(fmt::format("--atol must be 0 or a positive, finite value (got {})", o.atol));
  }
  if (o.rtol == 0.0 && o.atol == 0.0) {
    return fail("--rtol and --atol cannot both be 0 (IDA needs some tolerance)");
  }
  if (o.zeno_points < kMinZenoPoints || o.zeno_points > kMaxZenoPoints) {
    return fail(fmt::format("--zeno-points must be from {} to {} (got {})", kMinZenoPoints,
                            kMaxZenoPoints, o.zeno_points));
  }
  if (!(std::isfinite(o.zeno_window) && o.zeno_window > 0.0 && o.zeno_window <= kMaxZenoWindow)) {
    return fail(fmt::format("--zeno-window must be a positive time of at most {:g} s (got {})",
                            kMaxZenoWindow, o.zeno_window));
  }
  if (!(std::isfinite(o.zeno_gap) && o.zeno_gap > 0.0 && o.zeno_gap <= kMaxZenoGap)) {
    return fail(fmt::format("--zeno-gap must be a positive time of at most {:g} s (got {})",
                            kMaxZenoGap, o.zeno_gap));
  }
  return true;
}

bool same_file(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

// The outputs of one run, opened (not yet emptied) and checked against the inputs and each
// other before anything is truncated.
struct Outputs {
  OutputFile csv, events, print;
  bool has_events = false;

  std::vector<OutputFile*> all() {
    std::vector<OutputFile*> v{&csv};
    if (has_events) v.push_back(&events);
    v.push_back(&print);
    return v;
  }
};

// Returns 0, or the exit code after saying what is wrong.
int open_outputs(const RunOptions& o, const std::string& csv_path, const CheckedProgram& program,
                 Outputs& outs, std::ostream& err) {
  if (o.events == "-" && csv_path == "-") {
    err << "hcc: error: --out and --events are both standard output; they are two CSV "
           "formats: give one of them a file\n";
    return kExitUsage;
  }
  std::string error;
  outs.has_events = !o.events.empty();
  auto give_up = [&](const std::string& message) {
    err << "hcc: error: " << message << "\n";
    outs.csv.remove_if_created();
    outs.events.remove_if_created();
    return kExitUsage;
  };
  if (!outs.csv.open(csv_path, error)) return give_up(error);
  if (outs.has_events && !outs.events.open(o.events, error)) return give_up(error);
  // print() lines go to standard output unless a CSV is there; then to standard error.
  bool stdout_taken = csv_path == "-" || o.events == "-";
  if (!outs.print.adopt(stdout_taken ? STDERR_FILENO : STDOUT_FILENO,
                        stdout_taken ? "standard error" : "standard output", error)) {
    return give_up(error);
  }

  // Never write over an input: the model and every file it imports, compared by device and
  // inode (a symbolic link, a hard link or `./m.hcc` is the same file).
  std::vector<OutputFile*> outputs = outs.all();
  for (int f = 0; f < program.sources.file_count(); ++f) {
    const std::string& input = program.sources.name(f);
    struct stat st {};
    if (::stat(input.c_str(), &st) != 0) continue;
    for (const OutputFile* out : outputs) {
      if (out->regular() && same_file(out->identity(), st)) {
        std::string what = out == &outs.csv      ? "the CSV"
                           : out == &outs.events ? "the events log"
                                                 : "print output";
        return give_up(fmt::format(
            "refusing to write {} to {}: it is the input file '{}'{}", what, out->quoted_name(),
            input, out == &outs.csv && o.out.empty() ? " (give --out FILE.csv)" : ""));
      }
    }
  }
  // Two outputs in one regular file would interleave two formats. (print output is the
  // standard stream the user redirected: `2>&1` into a file is their choice.)
  for (size_t i = 0; i < outputs.size(); ++i) {
    if (outputs[i] == &outs.print) continue;
    for (size_t j = i + 1; j < outputs.size(); ++j) {
      if (outputs[j] == &outs.print) continue;
      if (outputs[i]->regular() && outputs[j]->regular() &&
          same_file(outputs[i]->identity(), outputs[j]->identity())) {
        return give_up(
            fmt::format("refusing to write two outputs to one file: {} and {} are the "
                        "same file",
                        outputs[i]->quoted_name(), outputs[j]->quoted_name()));
      }
    }
  }
  for (OutputFile* out : {&outs.csv, &outs.events}) {
    if (out->is_open() && !out->truncate(error)) return give_up(error);
  }
  return 0;
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "a signal";
  }
}

}  // namespace

int run_model(const RunOptions& o, std::ostream& err) {
  if (!validate(o, err)) return kExitUsage;
  double dt = output_step(o);
  std::map<std::string, double> overrides;
  if (!parse_params(o.params, overrides, err)) return kExitUsage;

  CheckedProgram program(o.max_errors);
  if (!program.set_warnings(o.warnings, err)) return kExitUsage;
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

  // The default CSV is FILE's stem + ".csv" in the current folder (for a model named `m.csv`
  // that is the model itself, which open_outputs refuses by inode); for a model read from
  // standard input it is standard output, as a filter.
  std::string csv_path = o.out;
  if (csv_path.empty()) {
    csv_path = o.file == kStdinFile ? std::string("-")
                                    : std::filesystem::path(o.file).stem().string() + ".csv";
  }

  SignalGuard signals;
  Outputs outs;
  if (int code = open_outputs(o, csv_path, program, outs, err)) return code;
  std::ostream csv(&outs.csv), events(&outs.events), print(&outs.print);

  runtime::CsvRecorder recorder(csv, outs.has_events ? &events : nullptr, o.record);
  std::vector<const OutputFile*> watched;
  for (const OutputFile* f : outs.all()) watched.push_back(f);
  GuardRecorder guard(recorder, watched);
  ProgressRecorder progress(guard, o.until);
  runtime::EngineOptions eo;
  eo.t_end = o.until;
  eo.dt = dt;
  eo.rtol = o.rtol;
  eo.atol = o.atol;
  eo.zeno_points = o.zeno_points;
  eo.zeno_window = o.zeno_window;
  eo.zeno_gap = o.zeno_gap;
  eo.agent_order_seed = o.agent_order;
  eo.interrupt_signal = &SignalGuard::pending;
  runtime::Engine engine(model, registry, eo, progress, print);

  int code = kExitOk;
  int interrupted = 0;
  const OutputFile* write_failed = nullptr;
  std::optional<runtime::RunError> run_error;
  {
    Flusher flusher(outs.all());
    try {
      engine.run();
    } catch (const Interrupted& i) {
      interrupted = i.signal;
    } catch (const OutputFailed& f) {
      write_failed = f.output;
    } catch (const runtime::RunError& e) {
      run_error = e;
    }
  }
  if (!interrupted && !write_failed && !run_error) interrupted = SignalGuard::pending();
  progress.clear_bar();
  // Everything buffered goes out before any message (print output may be on stderr too).
  for (OutputFile* f : outs.all()) {
    if (!f->flush_out() && !write_failed) write_failed = f;
  }
  std::string where =
      csv_path == "-" ? std::string("standard output") : fmt::format("'{}'", csv_path);
  if (!run_error && !interrupted && !write_failed) {
    report_pending(engine.pending_waits(), o.until, diags, err);
  }
  // A --record pattern that names nothing (a typo in a path) leaves its columns out
  // silently otherwise.
  for (const auto& p : recorder.unmatched()) {
    err << fmt::format("hcc: warning: --record '{}' matches no variable of the model\n", p);
  }
  if (run_error) {
    report(*run_error, diags, err);
    err << fmt::format("hcc: the run stopped at t = {}; the output up to there is in {}\n",
                       engine.time(), where);
    code = kExitRunFailure;
  }
  if (write_failed) {
    err << fmt::format("hcc: error: {}; the run stopped at t = {} (what was written is kept)\n",
                       write_failed->error(), engine.time());
    code = kExitIoError;
  }
  if (interrupted) {
    err << fmt::format("hcc: interrupted at t = {} ({}); the output up to there is in {}\n",
                       engine.time(), signal_name(interrupted), where);
    code = kExitSignalBase + interrupted;
  }
  if (o.stats) {
    const auto& s = engine.stats();
    err << fmt::format(
        "hcc: {} point phases ({} attempts), {} intervals, {} modes compiled, {} IDA steps, {} "
        "residual evaluations\n",
        s.point_phases, s.instant_attempts, s.intervals, s.modes_compiled, s.ida_steps,
        s.residual_evals);
    err << fmt::format(
        "hcc: {} IDA (re)initialisations, {} intervals went on without IDAReInit, {} starts "
        "tried again with the algebraic rates\n",
        s.ida_inits, s.ida_resumed, s.ida_start_retries);
    for (const auto& r : s.initial_values) err << "hcc: " << r << "\n";
    err << fmt::format(
        "hcc: {} modes held at most ({} evicted); {} point solvers built, {} held at most ({} "
        "evicted)\n",
        s.modes_live_peak, s.modes_evicted, s.point_solvers_built, s.point_solvers_live_peak,
        s.point_solvers_evicted);
    err << fmt::format(
        "hcc: {} variables ({} made by new, {} of them in the slot of a dead one); {} "
        "persistent agents at most, {} asleep at most\n",
        s.variables, s.locals_made, s.locals_reused, s.persistent_peak, s.asleep_peak);
    for (const auto& r : s.reductions) err << "hcc: " << r << "\n";
    if (!s.reductions.empty()) err << fmt::format("hcc: {} state re-selections\n", s.reselections);
  }
  return code;
}

}  // namespace hcc::cli
