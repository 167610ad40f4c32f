// Progress reporting for long work (bake, generate, compress, I/O).
//
// The library never prints: a stage reports to the process-wide ProgressSink, which the apps
// install (a bar with rate and ETA on a TTY, one line per stage otherwise, nothing with --quiet).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

namespace slf {

class ProgressSink {
public:
    virtual ~ProgressSink() = default;
    virtual void begin(const std::string& stage, std::uint64_t total, const std::string& unit) = 0;
    virtual void update(std::uint64_t done) = 0;  // thread-safe callers: see Progress
    virtual void end(double seconds, const std::string& summary) = 0;
    virtual void message(const std::string& line) = 0;  // a free-standing status line
    // A short figure shown after the running stage's bar (e.g. an estimated error); may be
    // ignored (logs show the stage's summary instead). Thread-safe callers: see Progress.
    virtual void note(const std::string& text) { (void)text; }
};

// Installs the sink used by every Progress (nullptr: silent). Not thread-safe; call at start-up.
void set_progress_sink(std::shared_ptr<ProgressSink> sink);
ProgressSink* progress_sink();

// Sink for terminals and logs: a redrawn bar on a TTY, one line per stage otherwise.
std::shared_ptr<ProgressSink> make_stderr_progress_sink();

// Reports a status line (e.g. one per compressor iteration) to the installed sink.
void progress_message(const std::string& line);

// One stage of work. add() may be called from any thread.
class Progress {
public:
    Progress(std::string stage, std::uint64_t total, std::string unit = "items");
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void add(std::uint64_t n);
    void note(const std::string& text);  // shown after the bar (ProgressSink::note)
    void finish(const std::string& summary = {});
    double elapsed_seconds() const;

private:
    struct State;
    std::unique_ptr<State> m_state;
};

}  // namespace slf
