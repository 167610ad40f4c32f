// slf: surface light field toolkit. Exit status: 0 success, 2 bad usage or bad input, 1 internal
// failure. Errors go to stderr as "error: <file>: expected ..., found ...".
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/memory_limit.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"

#include <cctype>
#include <filesystem>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <iostream>
#include <memory>
#include <new>
#include <unistd.h>

namespace slf::app {

GlobalOptions& global_options() {
    static GlobalOptions options;
    return options;
}

void print(const std::string& text) {
    if (!slf::dist::world().is_root()) return;  // mpirun: results come from the root alone
    std::fwrite(text.data(), 1, text.size(), stdout);
    std::fflush(stdout);
}

void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
    namespace fs = std::filesystem;
    auto same = [](const std::string& a, const std::string& b) {
        std::error_code ec;
        return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
    };
    for (size_t i = 0; i < outputs.size(); ++i) {
        const auto& o = outputs[i];
        if (o.path.empty()) continue;
        fs::path folder = fs::path(o.path).parent_path();
        if (folder.empty()) folder = ".";
        std::error_code ec;
        if (!fs::is_directory(folder, ec))
            throw slf::Error(o.option, "an output in an existing folder", fmt::format("no folder '{}'", folder.string()));
        // Writable for real (access() says yes to root everywhere, /proc included): create a probe.
        const fs::path probe = folder / fmt::format(".slf-probe-{}", ::getpid());
        const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
        if (fd < 0)
            throw slf::Error(o.option, "an output in a writable folder", fmt::format("'{}': {}", folder.string(), std::strerror(errno)));
        ::close(fd);
        ::unlink(probe.c_str());
        for (const auto& in : inputs)
            if (!in.path.empty() && same(o.path, in.path))
                throw slf::Error(o.option, fmt::format("an output other than the input {}", in.option), "'" + o.path + "'");
        for (size_t k = 0; k < i; ++k)
            if (!outputs[k].path.empty() && same(o.path, outputs[k].path))
                throw slf::Error(o.option, fmt::format("an output other than {}", outputs[k].option), "'" + o.path + "'");
    }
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
            if (!std::isfinite(v)) throw slf::Error(opt->get_name(), "a finite number", "'" + value + "'");
        }
    }
    for (const CLI::App* sub : app.get_subcommands()) check_finite_numbers(*sub);
}

// An output (-o/--output) that names an existing input of the same command would replace the
// input: refused for every subcommand at once, before anything runs. Inputs
// are the other option and positional values that name existing files.
void check_output_is_not_an_input(const CLI::App& app) {
    namespace fs = std::filesystem;
    for (const CLI::App* sub : app.get_subcommands()) {
        check_output_is_not_an_input(*sub);
        const CLI::Option* output = sub->get_option_no_throw("--output");
        if (!output || output->results().empty()) continue;
        std::error_code ec;
        const fs::path out = fs::weakly_canonical(output->results().front(), ec);
        if (ec) continue;
        for (const CLI::Option* opt : sub->get_options()) {
            if (opt == output) continue;
            for (const std::string& value : opt->results()) {
                if (value.empty() || !fs::exists(value, ec)) continue;
                if (fs::weakly_canonical(value, ec) == out && !ec)
                    throw slf::Error(output->get_name(), fmt::format("an output other than the input {}", opt->get_name()),
                                     "'" + output->results().front() + "'");
            }
        }
    }
}

}  // namespace

}  // namespace slf::app

int main(int argc, char** argv) {
    using namespace slf::app;
    // MPI when started by mpirun (src/dist); errors below end every rank (error_exit).
    slf::dist::Session dist_session(&argc, &argv);
    // slf --version [--gl]: before the parse (which requires a subcommand).
    {
        bool version = false, gl = false, other = false;
        for (int i = 1; i < argc; ++i) {
            const std::string arg = argv[i];
            if (arg == "--version") version = true;
            else if (arg == "--gl") gl = true;
            else if (arg == "-q" || arg == "--quiet") continue;
            else other = true;
        }
        if (version && !other) {
            try {
                print(version_text(gl));
                return 0;
            } catch (const slf::Error& e) {
                std::fprintf(stderr, "error: %s\n", e.what());
                return 2;
            }
        }
    }
    CLI::App app{"slf: precomputed global illumination as compressed surface light fields"};
    // --help shows every option's default (subcommands inherit this from the app).
    app.option_defaults()->always_capture_default();
    app.require_subcommand(1);
    app.fallthrough();
    app.add_flag("-q,--quiet", global_options().quiet, "No progress output");
    static bool version_flag = false, gl_flag = false;  // handled before the parse (above)
    app.add_flag("--version", version_flag, "Print the slfkit version and the library versions (with --gl: the GL renderer too)");
    app.add_flag("--gl", gl_flag, "With --version: open a headless GL context and print its renderer and version");
    std::string max_memory;
    app.add_option("--max-memory", max_memory,
                   "Largest allocation a reader or job may make, e.g. 4G, 512M (default: 75% of available memory)");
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
        return slf::dist::error_exit(fmt::format("error: {} (see --help)", e.what()), 2);
    }
    try {
        check_finite_numbers(app);
        check_output_is_not_an_input(app);
        if (!max_memory.empty()) slf::set_memory_limit_bytes(slf::parse_memory_size(max_memory, "--max-memory"));
    } catch (const slf::Error& e) {
        return slf::dist::error_exit(fmt::format("error: {}", e.what()), 2);
    }
    if (!global_options().quiet && slf::dist::world().is_root()) slf::set_progress_sink(slf::make_stderr_progress_sink());
    try {
        return run ? run() : 2;
    } catch (const slf::Error& e) {
        return slf::dist::error_exit(fmt::format("error: {}", e.what()), 2);
    } catch (const std::bad_alloc&) {
        return slf::dist::error_exit("error: internal: out of memory", 1);
    } catch (const std::exception& e) {
        return slf::dist::error_exit(fmt::format("error: internal: {}", e.what()), 1);
    }
}
