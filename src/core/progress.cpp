#include "slf/core/progress.h"

#include <fmt/format.h>

#include <atomic>
#include <cstdio>
#include <mutex>

#include <unistd.h>

namespace slf {

namespace {

std::shared_ptr<ProgressSink>& sink_slot() {
    static std::shared_ptr<ProgressSink> sink;
    return sink;
}

std::string format_duration(double s) {
    if (s < 60) return fmt::format("{:.1f}s", s);
    int m = static_cast<int>(s / 60);
    return fmt::format("{}m{:02d}s", m, static_cast<int>(s - 60 * m));
}

class StderrSink final : public ProgressSink {
public:
    StderrSink() : m_tty(::isatty(STDERR_FILENO) != 0) {}

    void begin(const std::string& stage, std::uint64_t total, const std::string& unit) override {
        std::lock_guard lock(m_mutex);
        m_stage = stage;
        m_total = total;
        m_unit = unit;
        m_note.clear();
        m_start = std::chrono::steady_clock::now();
        m_last_draw = m_start;
        if (m_tty) draw(0);
    }
    void update(std::uint64_t done) override {
        if (!m_tty) return;
        std::lock_guard lock(m_mutex);
        auto now = std::chrono::steady_clock::now();
        if (now - m_last_draw < std::chrono::milliseconds(100)) return;
        m_last_draw = now;
        draw(done);
    }
    void end(double seconds, const std::string& summary) override {
        std::lock_guard lock(m_mutex);
        double rate = seconds > 0 ? static_cast<double>(m_total) / seconds : 0.0;
        std::string line = fmt::format("{}: {} {} in {} ({:.3g} {}/s){}{}", m_stage, m_total, m_unit, format_duration(seconds), rate,
                                       m_unit, summary.empty() ? "" : ", ", summary);
        if (m_tty) std::fprintf(stderr, "\r\033[K%s\n", line.c_str());
        else std::fprintf(stderr, "%s\n", line.c_str());
        std::fflush(stderr);
    }
    void note(const std::string& text) override {
        std::lock_guard lock(m_mutex);
        m_note = text;
    }
    void message(const std::string& line) override {
        std::lock_guard lock(m_mutex);
        std::fprintf(stderr, "%s%s\n", m_tty ? "\r\033[K" : "", line.c_str());
        std::fflush(stderr);
    }

private:
    void draw(std::uint64_t done) {
        double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
        double frac = m_total ? static_cast<double>(done) / static_cast<double>(m_total) : 1.0;
        constexpr int kWidth = 30;
        int filled = static_cast<int>(frac * kWidth);
        std::string bar(static_cast<size_t>(filled), '#');
        bar.resize(kWidth, '.');
        double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
        double eta = rate > 0 ? static_cast<double>(m_total - done) / rate : 0.0;
        std::fprintf(stderr, "\r\033[K%s [%s] %3.0f%% %.3g %s/s ETA %s%s%s", m_stage.c_str(), bar.c_str(), 100 * frac, rate,
                     m_unit.c_str(), format_duration(eta).c_str(), m_note.empty() ? "" : ", ", m_note.c_str());
        std::fflush(stderr);
    }

    bool m_tty;
    std::mutex m_mutex;
    std::string m_stage, m_unit, m_note;
    std::uint64_t m_total = 0;
    std::chrono::steady_clock::time_point m_start, m_last_draw;
};

}  // namespace

void set_progress_sink(std::shared_ptr<ProgressSink> sink) { sink_slot() = std::move(sink); }
ProgressSink* progress_sink() { return sink_slot().get(); }
std::shared_ptr<ProgressSink> make_stderr_progress_sink() { return std::make_shared<StderrSink>(); }

void progress_message(const std::string& line) {
    if (auto* s = progress_sink()) s->message(line);
}

struct Progress::State {
    std::string stage;
    std::uint64_t total;
    std::atomic<std::uint64_t> done{0};
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    bool finished = false;
};

Progress::Progress(std::string stage, std::uint64_t total, std::string unit) : m_state(std::make_unique<State>()) {
    m_state->stage = std::move(stage);
    m_state->total = total;
    if (auto* s = progress_sink()) s->begin(m_state->stage, total, unit);
}

Progress::~Progress() = default;  // an unfinished stage (an exception) reports nothing more

void Progress::add(std::uint64_t n) {
    std::uint64_t done = m_state->done.fetch_add(n) + n;
    if (auto* s = progress_sink()) s->update(done);
}

void Progress::note(const std::string& text) {
    if (auto* s = progress_sink()) s->note(text);
}

void Progress::finish(const std::string& summary) {
    if (m_state->finished) return;
    m_state->finished = true;
    if (auto* s = progress_sink()) s->end(elapsed_seconds(), summary);
}

double Progress::elapsed_seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_state->start).count();
}

}  // namespace slf
