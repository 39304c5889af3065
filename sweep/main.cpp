// segsweep: batches of shaken-granular-bed simulations and their segregation regimes.

#include <CLI/CLI.hpp>
#include <iostream>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "AccuracyCommand.h"
#include "DiagnosticCommands.h"
#include "SweepCommands.h"

namespace {

// Memory a run frees stays in the process for the next allocations. glibc
// gives the top of a heap back to the system once 128 KiB are free there,
// and arrays of more than 128 KiB (a 20 000-grain bed's) back at every free;
// each page is then faulted in again, at 8 µs a fault on the 2-core virtual
// machine. Each of the bench's runs on a thousand grains began with some 600
// faults on two threads (380 on one), 4.6 % of its time: kept, two threads
// ran 3.8 % faster and one 0.7 % (10 alternating pairs; 10 and 9 in favour).
// 32 MiB is the largest array threshold glibc takes; past 512 MiB free, the
// top goes back.
void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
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
