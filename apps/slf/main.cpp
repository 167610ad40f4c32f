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

}  // namespace slf::app

int main(int argc, char** argv) {
    using namespace slf::app;
    CLI::App app{"slf: precomputed global illumination as compressed surface light fields"};
    app.require_subcommand(1);
    app.fallthrough();
    app.add_flag("-q,--quiet", global_options().quiet, "No progress output");
    std::function<int()> run;
    for (const Command& c : commands()) {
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
