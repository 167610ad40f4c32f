// slf: surface light field toolkit. Exit status: 0 success, 2 bad usage or bad input, 1 internal
// failure. Errors go to stderr as "error: <file>: expected ..., found ...".
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/progress.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <new>

namespace slf::app {

GlobalOptions& global_options() {
    static GlobalOptions options;
    return options;
}

void print(const std::string& text) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    std::fflush(stdout);
}

namespace {

const Command kCommands[] = {
    {"info", "Describe what an SLF file holds (size, directions, value range, bytes)", setup_info},
    {"import", "Build an SLF from a folder of per-view EXR images and directions.json", setup_import},
    {"export", "Write an SLF as a folder of per-view EXR images and directions.json", setup_export},
    {"slices", "Write a contact sheet of view slices (PNG), labelled with their directions", setup_slices},
    {"synth", "Synthesise an analytic SLF (and its mesh) with exactly known radiance", setup_synth},
    {"resample", "Resample an SLF to another direction set and/or pixel type", setup_resample},
};

}  // namespace

}  // namespace slf::app

int main(int argc, char** argv) {
    using namespace slf::app;
    CLI::App app{"slf: precomputed global illumination as compressed surface light fields"};
    app.require_subcommand(1);
    app.fallthrough();
    app.add_flag("-q,--quiet", global_options().quiet, "No progress output");
    std::function<int()> run;
    for (const Command& c : kCommands) {
        CLI::App* sub = app.add_subcommand(c.name, c.summary);
        auto runner = c.setup(*sub);
        sub->callback([&run, runner] { run = runner; });
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    if (!global_options().quiet) slf::set_progress_sink(slf::make_stderr_progress_sink());
    try {
        return run ? run() : 2;
    } catch (const slf::Error& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "error: internal: out of memory\n");
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: internal: %s\n", e.what());
        return 1;
    }
}
