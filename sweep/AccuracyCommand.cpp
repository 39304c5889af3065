#include "AccuracyCommand.h"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "AccuracyStudy.h"

namespace segsweep::cli {

namespace {

struct AccuracyOptions {
  std::string spec;
  std::string out = "results/accuracy";
  int threads = 1;
  bool plot = true;
};

// Single quotes for the shell.
std::string quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

void add_accuracy_command(CLI::App& app) {
  auto options = std::make_shared<AccuracyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "accuracy", "Accuracy against cost of the integrators and time steps: binary collisions, an elastic dense "
                  "bed and a short shaken paper scene, each against a high-accuracy reference; writes "
                  "accuracy.csv, accuracy.md, tradeoffs.csv and accuracy.png");
  cmd->add_option("spec", options->spec, "accuracy spec (JSON), e.g. specs/accuracy.json")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", options->out, "output folder")->capture_default_str();
  cmd->add_option("--threads", options->threads, "OpenMP threads of the study's runs")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_flag("!--no-plot", options->plot, "skip tools/plot_accuracy.py");
  cmd->callback([options] {
    const AccuracyOptions& o = *options;
    const accuracy::StudySpec spec = accuracy::load_study(o.spec);
    std::ostringstream command;
    command << "segsweep accuracy " << o.spec << " --out " << o.out << " --threads " << o.threads;
    const accuracy::StudyResult result = accuracy::run_study(spec, o.threads, std::cerr);
    const std::filesystem::path dir(o.out);
    accuracy::write_study(spec, result, dir, command.str());
    std::cout << "segsweep accuracy: wrote " << (dir / "accuracy.csv").string() << ", "
              << (dir / "accuracy.md").string() << ", " << (dir / "tradeoffs.csv").string() << " in "
              << result.wall_seconds << " s\n";
    for (const char* name : {"gear", "verlet"})
      if (const auto dt = accuracy::recommended_time_step(spec, result, name))
        std::cout << "  recommended dt (" << name << "): " << *dt << " s\n";
    if (!o.plot) return;
    const std::filesystem::path python = "/usr/bin/python3";
    std::filesystem::path script = std::filesystem::path(SEGSWEEP_SOURCE_DIR) / "tools" / "plot_accuracy.py";
    if (!std::filesystem::exists(script)) script = "tools/plot_accuracy.py";
    if (!std::filesystem::exists(python) || !std::filesystem::exists(script)) {
      std::cerr << "segsweep accuracy: no plot (" << python.string() << " or " << script.string() << " missing)\n";
      return;
    }
    const std::string call = python.string() + " " + quoted(script.string()) + " " +
                             quoted((dir / "accuracy.csv").string()) + " " + quoted((dir / "accuracy.png").string());
    if (std::system(call.c_str()) != 0) std::cerr << "segsweep accuracy: the plot script failed: " << call << "\n";
    else std::cout << "  plot: " << (dir / "accuracy.png").string() << "\n";
  });
}

}  // namespace segsweep::cli
