// Helpers shared by the test executables: scratch folders and running the `slf` command.
#pragma once

#include "slf/core/error.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

namespace slf::test {

// GL tests skip, with the reason, only where the machine lacks what they need (an EGL 4.5
// context, xvfb-run, osgviewer); SLF_REQUIRE_GL=1 (CI) turns every such skip into a failure.
inline bool gl_required() {
    const char* require = std::getenv("SLF_REQUIRE_GL");
    return require && std::string(require) == "1";
}

// A fresh scratch folder per test, removed afterwards unless the test failed.
inline std::filesystem::path scratch_dir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::filesystem::path dir = std::filesystem::temp_directory_path() / ("slfkit-test-" + std::to_string(::getpid())) /
                                (std::string(info->test_suite_name()) + "." + info->name());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

struct RunResult {
    int status = -1;  // exit status; 128 + signal when killed by a signal
    std::string out, err;
};

// Runs `slf ARGS` (a shell-quoted argument string), capturing stdout and stderr.
inline RunResult run_slf(const std::string& args, const std::filesystem::path& dir = std::filesystem::temp_directory_path()) {
    std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    std::string cmd = std::string("timeout 120 ") + SLF_BINARY + " --quiet " + args + " >" + out.string() + " 2>" + err.string();
    int raw = std::system(cmd.c_str());
    RunResult r;
    if (WIFEXITED(raw)) r.status = WEXITSTATUS(raw);
    else if (WIFSIGNALED(raw)) r.status = 128 + WTERMSIG(raw);
    auto slurp = [](const std::filesystem::path& p) {
        std::ifstream in(p);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    };
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

// Paths of files in `dir` whose name contains ".tmp" (left-over temporaries of atomic writes).
inline std::vector<std::string> temporaries(const std::filesystem::path& dir) {
    std::vector<std::string> found;
    for (auto& e : std::filesystem::recursive_directory_iterator(dir))
        if (e.path().filename().string().find(".tmp") != std::string::npos) found.push_back(e.path().string());
    return found;
}

// The message of the slf::Error that f throws, or "(no error)".
inline std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace slf::test

// Skips the test with the reason (an std::optional<std::string>; nullopt: nothing is missing),
// or fails it under SLF_REQUIRE_GL=1.
#define SLF_SKIP_WITHOUT_GL(reason_expr)                                                \
    do {                                                                                \
        if (const std::optional<std::string> why_ = (reason_expr)) {                    \
            if (::slf::test::gl_required()) FAIL() << "SLF_REQUIRE_GL=1 but " << *why_; \
            GTEST_SKIP() << *why_;                                                      \
        }                                                                               \
    } while (false)
