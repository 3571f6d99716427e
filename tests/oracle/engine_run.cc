#include "tests/oracle/engine_run.h"

#include <sstream>

#include "lang/checker.h"
#include "lang/loader.h"
#include "runtime/csv_recorder.h"
#include "runtime/engine.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"
#include "stdlib/register.h"

namespace hcc::oracle {

namespace {

// The CSV the user would get (runtime::CsvRecorder), read back.
void parse_csv(const std::string& csv, Trajectory& t) {
  std::istringstream in(csv);
  std::string line;
  if (!std::getline(in, line)) return;
  std::istringstream head(line);
  std::string cell;
  std::getline(head, cell, ',');  // time
  while (std::getline(head, cell, ',')) t.columns.push_back(cell);
  while (std::getline(in, line)) {
    std::istringstream r(line);
    Row row;
    std::getline(r, cell, ',');
    row.t = std::strtod(cell.c_str(), nullptr);
    while (std::getline(r, cell, ',')) row.values.push_back(std::strtod(cell.c_str(), nullptr));
    t.rows.push_back(std::move(row));
  }
}

}  // namespace

EngineResult run_engine(const std::string& text, double until, double dt) {
  EngineResult r;
  runtime::NativeRegistry registry;
  stdlib::register_all(registry);
  lang::SourceManager sources;
  lang::Diagnostics diags(sources, 20);
  lang::MemoryFileSource fs;
  lang::Compilation comp;
  lang::load_program_text("oracle.hcc", text, fs, {}, sources, diags, comp);
  lang::CheckResult checked;
  lang::NativeDecls decls = registry.declarations();  // ClassInfo points into it
  if (!diags.has_errors()) checked = lang::check(comp, decls, diags);
  if (diags.has_errors()) {
    std::ostringstream s;
    diags.print(s);
    r.error = "model does not check:\n" + s.str();
    return r;
  }
  runtime::Model model;
  try {
    model = runtime::instantiate(comp, checked, {}, &registry);
  } catch (const runtime::RunError& e) {
    r.error = std::string("instantiate: ") + e.what();
    return r;
  }
  runtime::EngineOptions opt;
  opt.t_end = until;
  opt.dt = dt;
  std::ostringstream csv;
  runtime::CsvRecorder rec(csv, nullptr, {});
  std::ostringstream printed;
  runtime::Engine engine(model, registry, opt, rec, printed);
  try {
    engine.run();
    r.ok = true;
  } catch (const runtime::RunError& e) {
    r.error = std::string("run error at t = ") + std::to_string(engine.time()) + ": " + e.what();
  } catch (const std::exception& e) {
    r.error = std::string("exception at t = ") + std::to_string(engine.time()) + ": " + e.what();
  }
  rec.end();
  parse_csv(csv.str(), r.traj);
  std::istringstream lines(printed.str());
  for (std::string line; std::getline(lines, line);) r.traj.prints.push_back(line);
  return r;
}

}  // namespace hcc::oracle
