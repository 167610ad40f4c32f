// slf: surface light field toolkit. Exit status: 0 success, 2 bad usage or bad input, 1 internal
// failure. Errors go to stderr as "error: <file>: expected ..., found ...".
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/progress.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// Every option value that is a number must be finite: "nan", "inf" and overflowing literals like
// 1e999 are refused for every option of every subcommand at once (CLI11's range checks let NaN
// through, since every comparison with it is false).
void check_finite_numbers(const CLI::App& app) {
    for (const CLI::Option* opt : app.get_options()) {
        for (const std::string& value : opt->results()) {
            if (value.empty()) continue;
            const char* begin = value.c_str();
            char* end = nullptr;
            const double v = std::strtod(begin, &end);
            if (end == begin || *end != '\0') continue;  // not a plain number (a path, a spec)
            if (!std::isfinite(v))
                throw slf::Error(opt->get_name(), "a finite number", "'" + value + "'");
        }
    }
    for (const CLI::App* sub : app.get_subcommands()) check_finite_numbers(*sub);
}

}  // namespace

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
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // One line with the project's prefix (CLI11 would print its message and the usage).
        std::fprintf(stderr, "error: %s (see --help)\n", e.what());
        return 2;
    }
    try {
        check_finite_numbers(app);
    } catch (const slf::Error& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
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
