// hcc: the HybridCC command-line driver. The one place that knows every layer: it
// registers the standard library's natives and dispatches subcommands.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <iostream>

#include "cli/check_command.h"
#include "cli/exit_codes.h"

#ifndef HCC_VERSION
#define HCC_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  using namespace hcc::cli;
  CLI::App app{"hcc: the HybridCC hybrid constraint language interpreter", "hcc"};
  app.set_version_flag("--version", std::string("hcc ") + HCC_VERSION);
  app.require_subcommand(1);

  CheckOptions check;
  auto* check_cmd = app.add_subcommand("check", "Parse and check models without running them");
  check_cmd->add_option("files", check.files, "Model files (.hcc)")->required();
  check_cmd->add_option("-I,--include", check.include_dirs, "Extra folder to search for imports");
  check_cmd->add_option("--max-errors", check.max_errors, "Stop after this many errors")
      ->check(CLI::Range(1, 100000))
      ->default_val(20);
  check_cmd->add_flag("--dump-ast", check.dump_ast, "Print the main file's syntax tree");
  check_cmd->add_flag("-q,--quiet", check.quiet, "Print nothing for valid files");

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

  if (check_cmd->parsed()) return run_check(check, std::cout, std::cerr);
  return kExitUsage;
}
