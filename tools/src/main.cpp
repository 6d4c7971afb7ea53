// cavemap: the command-line tool (one binary, subcommands; docs/architecture.md, "The `cavemap`
// command-line contract").

#include <cstdio>

#include <CLI/CLI.hpp>

#include "cavemap/protocol/common/log.hpp"
#include "subcommands.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  using namespace cavemap;
  CLI::App cli{"cavemap: 3-D mapping of underwater caves with a scanning sonar"};
  cli.set_version_flag("--version", CAVEMAP_VERSION);
  cli.require_subcommand(1);
  tools::Action action;
  tools::add_decode(cli, action);
  tools::add_demo(cli, action);
  tools::add_map(cli, action);
  tools::add_import_v4log(cli, action);
  tools::add_fill(cli, action);
  tools::add_status(cli, action);
  tools::add_log(cli, action);
  tools::add_replay(cli, action);
  tools::add_sim(cli, action);
  tools::add_watch(cli, action);
  tools::add_slice(cli, action);
  tools::add_export(cli, action);
  tools::add_track(cli, action);
  tools::add_view(cli, action);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  log::configure(spdlog::level::warn, log::Style::terminal);
  try {
    return action ? action() : 0;
  } catch (const tools::CommandError& e) {
    std::fprintf(stderr, "cavemap: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cavemap: %s\n", e.what());
    return 1;
  }
}
