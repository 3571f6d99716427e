// Runs a model held in a string through the whole pipeline (parse, check, instantiate,
// simulate) and keeps what the recorder saw, for engine tests.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "lang/checker.h"
#include "lang/loader.h"
#include "runtime/engine.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"
#include "stdlib/register.h"

namespace hcc::runtime::testing {

struct Event {
  double t;
  std::string cause;
  std::vector<std::string> changed;
};

class CaptureRecorder : public Recorder {
 public:
  void begin(const Model&) override {}
  void row(double t, const Model& m, bool left) override {
    rows.push_back({t, left, {}});
    for (const auto& v : m.vars) {
      if (!v.local) rows.back().values[v.path] = v.value;
    }
  }
  void event(double t, const std::string& cause, const std::vector<int>& changed,
             const Model& m) override {
    Event e{t, cause, {}};
    for (int i : changed) e.changed.push_back(m.vars[static_cast<size_t>(i)].path);
    events.push_back(e);
  }
  struct Row {
    double t;
    bool left;
    std::map<std::string, double> values;
  };
  std::vector<Row> rows;
  std::vector<Event> events;
};

struct RunResult {
  bool ok = false;
  std::string error;  // the RunError's message when !ok
  double t_end = 0.0;
  std::string printed;
  CaptureRecorder rec;
  std::map<std::string, double> final_values;
  EngineStats stats;

  double at_end(const std::string& path) const { return final_values.at(path); }
  /// Times of the events whose changed variables include `path`.
  std::vector<double> change_times(const std::string& path) const {
    std::vector<double> v;
    for (const auto& e : rec.events) {
      for (const auto& c : e.changed) {
        if (c == path) v.push_back(e.t);
      }
    }
    return v;
  }
};

inline RunResult run_text(const std::string& text, double until, EngineOptions opt = {},
                          const std::map<std::string, double>& params = {}) {
  RunResult r;
  NativeRegistry registry;
  stdlib::register_all(registry);
  lang::SourceManager sources;
  lang::Diagnostics diags(sources, 50);
  lang::MemoryFileSource fs;
  lang::Compilation comp;
  lang::load_program_text("model.hcc", text, fs, {}, sources, diags, comp);
  lang::CheckResult checked;
  lang::NativeDecls decls = registry.declarations();  // ClassInfo points into it
  if (!diags.has_errors()) checked = lang::check(comp, decls, diags);
  if (diags.has_errors()) {
    std::ostringstream s;
    diags.print(s);
    ADD_FAILURE() << "model does not check:\n" << s.str();
    return r;
  }
  Model model;
  try {
    model = instantiate(comp, checked, params, &registry);
  } catch (const RunError& e) {
    r.error = e.what();
    return r;
  }
  opt.t_end = until;
  std::ostringstream printed;
  Engine engine(model, registry, opt, r.rec, printed);
  try {
    engine.run();
    r.ok = true;
  } catch (const RunError& e) {
    r.error = e.what();
  }
  r.t_end = engine.time();
  r.printed = printed.str();
  r.stats = engine.stats();
  for (const auto& v : model.vars) {
    if (!v.local) r.final_values[v.path] = v.value;
  }
  return r;
}

}  // namespace hcc::runtime::testing
