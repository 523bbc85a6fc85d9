// xacktr: expert-augmented ACKTR training and the tools around it. `xacktr --help` lists the
// subcommands; every subcommand has --help.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "commands.h"
#include "xacktr/core/error.h"
#include "xacktr/runtime/kernels.h"

int main(int argc, char** argv) {
  CLI::App app{"xacktr: expert-augmented actor-critic (ACKTR + expert gradient) on multicore CPUs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "xacktr 0.1.0\n" + xacktr::runtime::kernels_description());
  xacktr::cli::add_envs_command(app);
  xacktr::cli::add_render_command(app);
  xacktr::cli::add_play_command(app);
  xacktr::cli::add_train_command(app);
  xacktr::cli::add_eval_command(app);
  xacktr::cli::add_export_command(app);
  xacktr::cli::add_plot_command(app);
  xacktr::cli::add_expert_command(app);
  xacktr::cli::add_metrics_command(app);
  xacktr::cli::add_experiment_command(app);
  if (argc >= 2 && argv[1][0] != '-') {
    const std::string name = argv[1];
    const auto subs = app.get_subcommands([&](CLI::App* sub) { return sub->get_name() == name; });
    if (subs.empty()) {
      std::fprintf(stderr, "xacktr: error: unknown subcommand '%s' (xacktr --help lists them)\n",
                   xacktr::printable(name).c_str());
      return static_cast<int>(xacktr::ExitCode::kUsage);
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    // A subcommand's own non-zero exit code (e.g. 130 when stopped by a signal), already reported.
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : static_cast<int>(xacktr::ExitCode::kUsage);
  } catch (const xacktr::Error& e) {
    std::fprintf(stderr, "xacktr: error: %s\n", e.what());
    return static_cast<int>(e.exit_code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xacktr: error: %s\n", e.what());
    return static_cast<int>(xacktr::ExitCode::kFailure);
  }
  return 0;
}
