// GPU frame times without stalling the pipeline: GL_TIME_ELAPSED queries in a ring, read back
// frames later when their results are available (never waited for), so a frame loop needs no
// glFinish. Where the driver's timer has no meaning for the work (llvmpipe times its rasteriser
// threads only, not the binning on the calling thread), frames over wall time are the measure;
// both are reported by `slf view` and bench/render.cpp.
#pragma once

#include "slf/render/gl_util.h"

#include <array>
#include <optional>

namespace slf {

class FrameTimer {
public:
    FrameTimer();
    ~FrameTimer();
    FrameTimer(const FrameTimer&) = delete;
    FrameTimer& operator=(const FrameTimer&) = delete;

    // Brackets one frame's GL commands; at most one open at a time. A slot whose result is not
    // yet read when the ring wraps is dropped (its frame is not timed).
    void begin();
    void end();
    // The elapsed milliseconds of the latest frame whose result has arrived since the last call,
    // without waiting; nothing when none has.
    std::optional<double> poll();

    static constexpr int kSlots = 4;

private:
    std::array<GLuint, kSlots> m_queries{};
    std::array<bool, kSlots> m_pending{};
    int m_next = 0;
    bool m_open = false;
};

}  // namespace slf
