#pragma once
// The man page and the bash completion, generated from the command line's own definition (every
// subcommand, option and description CLI11 holds), so they never drift from what volcast accepts.
#include <string>

#include <CLI/CLI.hpp>

namespace volcast::cli {

// A roff man page, section 1.
std::string man_page(const CLI::App& app, const std::string& version);

// A bash completion script defining _volcast and registering it for `volcast`: subcommands first, then
// each subcommand's options; files for everything else.
std::string bash_completion(const CLI::App& app);

}  // namespace volcast::cli
