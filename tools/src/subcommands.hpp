#pragma once
// The cavemap subcommands. Each add_* registers one subcommand on the CLI; when it is chosen,
// its callback stores the work in `action`, which main() runs after parsing. A subcommand
// returns its exit code, or throws CommandError with a one-line reason (exit 1).

#include <functional>
#include <stdexcept>

#include <CLI/CLI.hpp>

namespace cavemap::tools {

using Action = std::function<int()>;

class CommandError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void add_decode(CLI::App& app, Action& action);
void add_demo(CLI::App& app, Action& action);
void add_map(CLI::App& app, Action& action);
void add_import_v4log(CLI::App& app, Action& action);
void add_fill(CLI::App& app, Action& action);
void add_status(CLI::App& app, Action& action);
void add_log(CLI::App& app, Action& action);
void add_replay(CLI::App& app, Action& action);
void add_sim(CLI::App& app, Action& action);
void add_watch(CLI::App& app, Action& action);
void add_slice(CLI::App& app, Action& action);
void add_export(CLI::App& app, Action& action);
void add_track(CLI::App& app, Action& action);
void add_view(CLI::App& app, Action& action);

}  // namespace cavemap::tools
