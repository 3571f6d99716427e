// libFuzzer target: a model's text through everything `hcc run` does with it: load,
// check, instantiate (with the standard library's natives), run the engine, write the CSV
// and events, and render any run error as a diagnostic. The amount of work is bounded so
// that one input takes milliseconds to a few seconds: a short simulated time and a cap on
// the recorded rows and events (each point phase records at least one), and models over a
// size are instantiated but not run. Imports resolve
// in memory: the rover library (read once at start-up) and one small class, never the
// disk; DemTerrain is refused (it reads files). Any crash, sanitizer report, escaped
// exception (the CLI would die of it too), hang (-timeout) or runaway memory
// (-rss_limit_mb) is a bug.
//
// The same entry point runs in the normal build over tests/fuzz/regressions/ (see
// replay_main.cc), so every finding kept there is a regression test.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <ostream>
#include <sstream>
#include <streambuf>
#include <string>
#include <utility>
#include <vector>

#include "lang/checker.h"
#include "lang/loader.h"
#include "runtime/csv_recorder.h"
#include "runtime/engine.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"
#include "stdlib/register.h"

#ifndef HCC_SOURCE_DIR
#error "HCC_SOURCE_DIR must name the source tree (set by tests/fuzz/CMakeLists.txt)"
#endif

namespace {

// Simulated time per input: long enough for several intervals, events and waits of the
// test models (most use --until 1 to 10), short enough to keep an input cheap.
constexpr double kFuzzUntil = 3.0;
constexpr double kFuzzDt = 0.1;
// Rows and events one input may record before the run is stopped: about 15x what a
// steady run to kFuzzUntil records, so it cuts only models that chatter (every point phase
// records, so this also bounds the number of point phases).
constexpr long kMaxRecords = 500;
// Models with more variables are instantiated but not run: under the sanitizers and the
// coverage instrumentation a point phase of a 500-variable model (five rovers) takes
// seconds (the structural analysis), which would make such inputs look like hangs and
// starve the fuzzer. Two rovers fit.
constexpr size_t kMaxRunVariables = 250;

// The library files a fuzz input may import, by the name it imports them with.
const char* const kLibraryFiles[] = {"rovers/marsokhod.hcc", "rovers/ground.hcc"};

// Thrown by the recorder when the budget is spent; not a std::exception, so the engine's
// own error handling lets it through.
struct BudgetSpent {};

class BoundedRecorder : public hcc::runtime::Recorder {
 public:
  explicit BoundedRecorder(hcc::runtime::Recorder& inner) : inner_(inner) {}
  void begin(const hcc::runtime::Model& model) override { inner_.begin(model); }
  void row(double t, const hcc::runtime::Model& model, bool left_limit) override {
    spend();
    inner_.row(t, model, left_limit);
  }
  void event(double t, const std::string& cause, const std::vector<int>& changed,
             const hcc::runtime::Model& model) override {
    spend();
    inner_.event(t, cause, changed, model);
  }
  void end() override { inner_.end(); }

 private:
  void spend() {
    if (++records_ > kMaxRecords) throw BudgetSpent{};
  }
  hcc::runtime::Recorder& inner_;
  long records_ = 0;
};

// Discards what is written (the CSV, the events, print output) after formatting it.
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return traits_type::not_eof(c); }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

const std::vector<std::pair<std::string, std::string>>& library() {
  static const auto files = [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const char* name : kLibraryFiles) {
      std::ifstream in(std::string(HCC_SOURCE_DIR) + "/" + name, std::ios::binary);
      out.emplace_back(name, std::string(std::istreambuf_iterator<char>(in), {}));
    }
    return out;
  }();
  return files;
}

void report(const hcc::runtime::RunError& e, hcc::lang::Diagnostics& diags, std::ostream& out) {
  if (!e.where().valid()) return;
  hcc::lang::Diagnostic* d = diags.error(e.where(), e.what());
  for (const auto& [r, text] : e.notes) {
    if (r.valid()) hcc::lang::Diagnostics::note(d, r, text);
  }
  diags.print(out);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace lang = hcc::lang;
  namespace runtime = hcc::runtime;
  std::string text(reinterpret_cast<const char*>(data), size);
  lang::MemoryFileSource fs;
  for (const auto& [name, content] : library()) fs.add(name, content);
  fs.add("lib.hcc", "class Lib(k = 1) { var x; method m(a) { x = a } function f(z) = z * k; }\n");

  runtime::NativeRegistry registry;
  hcc::stdlib::StdlibOptions so;
  so.allow_files = false;
  hcc::stdlib::register_all(registry, so);
  lang::NativeDecls natives = registry.declarations();

  lang::SourceManager sources;
  lang::Diagnostics diags(sources, 20);
  lang::Compilation comp;
  lang::load_program_text("fuzz.hcc", std::move(text), fs, {}, sources, diags, comp);
  lang::CheckResult checked;
  if (!diags.has_errors()) checked = lang::check(comp, natives, diags);
  NullBuffer null_buffer;
  std::ostream sink(&null_buffer);
  diags.print(sink);
  if (diags.has_errors()) return 0;

  // As `hcc run` does (cli/run_command.cc): only a RunError is expected from
  // instantiation; anything else escaping would end the CLI too.
  runtime::Model model;
  try {
    model = runtime::instantiate(comp, checked, {}, &registry);
  } catch (const runtime::RunError& e) {
    report(e, diags, sink);
    return 0;
  }
  if (model.vars.size() > kMaxRunVariables) return 0;
  runtime::CsvRecorder csv(sink, &sink, {});
  BoundedRecorder recorder(csv);
  runtime::EngineOptions eo;
  eo.t_end = kFuzzUntil;
  eo.dt = kFuzzDt;
  runtime::Engine engine(model, registry, eo, recorder, sink);
  try {
    engine.run();
  } catch (const runtime::RunError& e) {
    report(e, diags, sink);
  } catch (const BudgetSpent&) {
    // The input ran out of budget: fine, it did not crash in what it ran.
  }
  return 0;
}
