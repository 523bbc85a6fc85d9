// Subcommands of the `xacktr` tool. Each cmd_<name>.cpp defines add_<name>_command, which adds a
// CLI11 subcommand whose callback does the work; errors propagate as xacktr::Error and main()
// maps them to exit codes (docs/CONTRIBUTING.md).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace xacktr::cli {

void add_envs_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_play_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_expert_command(CLI::App& app);
void add_metrics_command(CLI::App& app);
void add_experiment_command(CLI::App& app);

}  // namespace xacktr::cli
