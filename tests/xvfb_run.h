// The command prefix that runs a GLX test program on its own Xvfb screen.
#pragma once

#include <string>

namespace slf::test {

// `timeout 120 xvfb-run -a` with the screen `screen` (WxHxDEPTH) and any further Xvfb arguments.
// -noreset: without it Xvfb resets when its last client disconnects and then signals xvfb-run
// (SIGUSR1) a second time. When that signal lands while xvfb-run's exit trap runs `rm -r` on its
// auth folder, dash reports the rm as failed and xvfb-run exits 5 ("problem while cleaning up
// temporary directory") instead of with the program's status. By hand, a client that exits
// 40-60 ms after disconnecting hits it 5 times in 30, and 0 in 30 with -noreset.
inline std::string xvfb_run(const std::string& screen = "640x480x24", const std::string& xvfb_args = "") {
    std::string server = "-screen 0 " + screen + " -noreset";
    if (!xvfb_args.empty()) server += " " + xvfb_args;
    return "timeout 120 xvfb-run -a -s '" + server + "' ";
}

}  // namespace slf::test
