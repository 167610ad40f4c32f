// The `slf` command: a table of subcommands, one file each.
#pragma once

#include "slf/core/progress.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <functional>
#include <span>
#include <string>

namespace slf::app {

// Adds a subcommand's options to `sub`; returns what runs it once the line is parsed (its
// return value is the exit status).
using Setup = std::function<std::function<int()>(CLI::App& sub)>;

struct Command {
    const char* name;
    const char* summary;
    Setup setup;
};

std::function<int()> setup_info(CLI::App& sub);
std::function<int()> setup_import(CLI::App& sub);
std::function<int()> setup_export(CLI::App& sub);
std::function<int()> setup_export_gltf(CLI::App& sub);
std::function<int()> setup_slices(CLI::App& sub);
std::function<int()> setup_synth(CLI::App& sub);
std::function<int()> setup_resample(CLI::App& sub);
std::function<int()> setup_bake(CLI::App& sub);
std::function<int()> setup_scene(CLI::App& sub);
std::function<int()> setup_compress(CLI::App& sub);
std::function<int()> setup_decompress(CLI::App& sub);
std::function<int()> setup_eval(CLI::App& sub);
std::function<int()> setup_rd(CLI::App& sub);
std::function<int()> setup_btf(CLI::App& sub);
std::function<int()> setup_generate(CLI::App& sub);
std::function<int()> setup_swap(CLI::App& sub);
std::function<int()> setup_precompute(CLI::App& sub);
std::function<int()> setup_fidelity(CLI::App& sub);
std::function<int()> setup_render(CLI::App& sub);
std::function<int()> setup_view(CLI::App& sub);

// The table (commands.cpp).
std::span<const Command> commands();

// Global flags shared by every subcommand.
struct GlobalOptions {
    bool quiet = false;
};
GlobalOptions& global_options();

// `slf --version [--gl]` (version.cpp): slfkit's and the libraries' versions; with gl, the GL
// renderer of a headless context.
std::string version_text(bool gl);

// Runs f() as one progress stage (slf/core/progress.h: a line with its time, a bar on a TTY), for
// library calls that report no progress of their own (reading, writing a file).
template <class F>
auto progress_stage(const std::string& stage, const std::string& summary, F&& f) {
    Progress p(stage, 1, "steps");
    if constexpr (std::is_void_v<decltype(f())>) {
        f();
        p.add(1);
        p.finish(summary);
    } else {
        auto result = f();
        p.add(1);
        p.finish(summary);
        return result;
    }
}

// Prints to stdout (results), used by the commands.
void print(const std::string& text);

// For commands with several outputs, before any is written: every output's folder exists and is
// writable, no output names an input, no two outputs are the same file. Throws slf::Error
// naming the option. So a second output that cannot be written never leaves the first behind.
// Entries: {option, path}; empty paths are skipped.
struct NamedPath {
    const char* option;
    std::string path;
};
void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

}  // namespace slf::app
