// hcc: the HybridCC command-line driver. The one place that knows every layer: it
// registers the standard library's natives and dispatches subcommands.
#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <iostream>

#include "cli/check_command.h"
#include "cli/exit_codes.h"
#include "cli/number_option.h"
#include "cli/plot_command.h"
#include "cli/run_command.h"

#ifndef HCC_VERSION
#define HCC_VERSION "0.0.0"
#endif

namespace {

// A standard descriptor that was closed (`hcc run ... >&-`) would be reused by the next
// open(), and the CSV would become "standard output". Hold each closed one with /dev/null
// opened read-only: writes to it fail (EBADF), so they are reported, not silently lost.
void hold_closed_std_fds() {
  for (int fd = 0; fd <= 2; ++fd) {
    if (fcntl(fd, F_GETFD) == -1 && errno == EBADF) {
      int got = open("/dev/null", O_RDONLY);
      if (got >= 0 && got != fd) close(got);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hcc::cli;
  hold_closed_std_fds();
  CLI::App app{"hcc: the HybridCC hybrid constraint language interpreter", "hcc"};
  app.set_version_flag("--version", std::string("hcc ") + HCC_VERSION);
  app.require_subcommand(1);

  CheckOptions check;
  auto* check_cmd = app.add_subcommand("check", "Parse and check models without running them");
  check_cmd->add_option("files", check.files, "Model files (.hcc)")->required();
  check_cmd->add_option("-I,--include", check.include_dirs, "Extra folder to search for imports")
      ->allow_extra_args(false);
  check_cmd->add_option("--max-errors", check.max_errors, "Stop after this many errors")
      ->check(whole_number())
      ->check(CLI::Range(1, kMaxErrorsLimit))
      ->default_val(20);
  check_cmd->add_flag("--dump-ast", check.dump_ast, "Print the main file's syntax tree");
  check_cmd->add_flag("-q,--quiet", check.quiet, "Print nothing for valid files");
  check_cmd
      ->add_option("-W", check.warnings,
                   fmt::format("-Wno-<name> silences a warning ({})", hcc::lang::warning_names()))
      ->allow_extra_args(false);

  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "Check and simulate a model, writing a CSV");
  run_cmd->add_option("file", run.file, "Model file (.hcc)")->required();
  run_cmd->add_option("--until", run.until, "End time of the run (s)")
      ->required()
      ->check(decimal_number());
  auto* dt_opt = run_cmd->add_option("--dt", run.dt, "Output step (s); default: until/100")
                     ->check(decimal_number());
  run_cmd
      ->add_option(
          "--max-rows", run.max_rows,
          fmt::format("Most output rows (until/dt) allowed; default {:g}", kDefaultMaxRows))
      ->check(decimal_number());
  run_cmd->add_option("--out", run.out, "CSV file ('-' for standard output); default: FILE.csv");
  run_cmd->add_option("--events", run.events,
                      "Write the events log (CSV) to this file ('-' for standard output)");
  run_cmd->add_option("--record", run.record, "Record only paths matching this glob (repeatable)");
  run_cmd->add_option("--param", run.params, "Override a parameter: path=value (repeatable)");
  run_cmd->add_option("-I,--include", run.include_dirs, "Extra folder to search for imports")
      ->allow_extra_args(false);
  run_cmd->add_option("--rtol", run.rtol, "Relative tolerance of IDA")
      ->check(decimal_number())
      ->default_val(1e-6);
  run_cmd->add_option("--atol", run.atol, "Absolute tolerance of IDA")
      ->check(decimal_number())
      ->default_val(1e-8);
  run_cmd
      ->add_option("--zeno-points", run.zeno_points,
                   "Zeno guard: this many point phases in a row, each within --zeno-window of "
                   "the last, stop the run")
      ->check(whole_number())
      ->default_val(50);
  run_cmd->add_option("--zeno-window", run.zeno_window, "Zeno guard window (s)")
      ->check(decimal_number())
      ->default_val(1e-8);
  run_cmd
      ->add_option("--zeno-gap", run.zeno_gap,
                   "Zeno guard for accumulating events: stop when a guard's firings come at "
                   "geometrically shrinking gaps below this (s, relative to max(1, t))")
      ->check(decimal_number())
      ->default_val(1e-6);
  run_cmd
      ->add_option("--agent-order", run.agent_order,
                   "Testing aid: run the agents in a permutation drawn from this seed (0: the "
                   "text's order); a model's result must not depend on it")
      ->check(whole_number())
      ->default_val(0);
  run_cmd->add_option("--max-errors", run.max_errors, "Stop after this many model errors")
      ->check(whole_number())
      ->check(CLI::Range(1, kMaxErrorsLimit))
      ->default_val(20);
  run_cmd->add_flag("--stats", run.stats, "Print solver statistics on standard error");
  run_cmd->add_option("-W", run.warnings, "-Wno-<name> silences a warning, as for check")
      ->allow_extra_args(false);

  PlotOptions plot;
  auto* plot_cmd =
      app.add_subcommand("plot", "Draw x-y plots of CSV files written by 'hcc run' (SVG, PNG)");
  plot_cmd->add_option("files", plot.files, "CSV files; series k reads file k (or the last)")
      ->required();
  plot_cmd->add_option("--x", plot.xs, "x column of a series (repeat once per series)");
  plot_cmd->add_option("--y", plot.ys, "y column of a series (repeat once per series)");
  plot_cmd->add_option("--label", plot.labels, "legend label of a series (in order)");
  plot_cmd->add_option("--color", plot.colors, "colour #rrggbb of a series (in order)");
  plot_cmd->add_option("--out", plot.svg_out, "SVG output file");
  plot_cmd->add_option("--png", plot.png_out, "PNG output file");
  plot_cmd->add_option("--title", plot.title, "Title above the plot");
  plot_cmd->add_option("--xlabel", plot.xlabel, "x axis label (default: the first --x)");
  plot_cmd->add_option("--ylabel", plot.ylabel, "y axis label (default: the first --y)");
  plot_cmd->add_flag("--equal", plot.equal_aspect, "Equal scale on both axes");
  plot_cmd->add_option("--width", plot.width, "Width (points / pixels)")
      ->check(whole_number())
      ->capture_default_str();
  plot_cmd->add_option("--height", plot.height, "Height (points / pixels)")
      ->check(whole_number())
      ->capture_default_str();
  plot_cmd->add_option("--terrain", plot.terrain_file,
                       "Draw this DEM (ESRI grid, GeoTIFF, any GDAL raster) under the series");
  plot_cmd->add_option("--terrain-generator", plot.terrain_generator,
                       "Draw the crater generator under the series: SEED or "
                       "seed=S,size=M,cell=M,craters=N,rocks=N,interpolation=bicubic|bilinear");
  plot_cmd->add_option("--shade", plot.shade,
                       "Terrain image: hillshade (sun at azimuth 315, altitude 45; the "
                       "default) or height");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  run.dt_given = dt_opt->count() > 0;

  if (check_cmd->parsed()) return run_check(check, std::cout, std::cerr);
  if (run_cmd->parsed()) return run_model(run, std::cerr);
  if (plot_cmd->parsed()) return run_plot(plot, std::cerr);
  return kExitUsage;
}
