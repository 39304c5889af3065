// segsweep: batches of shaken-granular-bed simulations and their segregation regimes.

#include <CLI/CLI.hpp>
#include <iostream>

#include "AccuracyCommand.h"
#include "DiagnosticCommands.h"
#include "SweepCommands.h"

int main(int argc, char** argv) {
  CLI::App app{"segsweep: granular segregation sweeps (Brazil-nut and whale effects) on the model of "
               "Gallas, Herrmann, Poeschel & Sokolowski (1996)"};
  app.require_subcommand(1);
  segsweep::cli::add_sweep_commands(app);
  segsweep::cli::add_contact_command(app);
  segsweep::cli::add_bench_command(app);
  segsweep::cli::add_accuracy_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "segsweep: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
