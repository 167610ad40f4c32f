#include "slf/render/frame_timer.h"

#include "slf/core/error.h"

namespace slf {

FrameTimer::FrameTimer() { glCreateQueries(GL_TIME_ELAPSED, kSlots, m_queries.data()); }

FrameTimer::~FrameTimer() { glDeleteQueries(kSlots, m_queries.data()); }

void FrameTimer::begin() {
    SLF_CHECK(!m_open, "FrameTimer::begin inside an open frame");
    m_pending[static_cast<std::size_t>(m_next)] = false;  // an unread result in this slot is dropped
    glBeginQuery(GL_TIME_ELAPSED, m_queries[static_cast<std::size_t>(m_next)]);
    m_open = true;
}

void FrameTimer::end() {
    SLF_CHECK(m_open, "FrameTimer::end without begin");
    glEndQuery(GL_TIME_ELAPSED);
    m_pending[static_cast<std::size_t>(m_next)] = true;
    m_next = (m_next + 1) % kSlots;
    m_open = false;
}

std::optional<double> FrameTimer::poll() {
    std::optional<double> latest;
    // Oldest first, from the slot after the newest.
    for (int i = 0; i < kSlots; ++i) {
        const auto s = static_cast<std::size_t>((m_next + i) % kSlots);
        if (!m_pending[s]) continue;
        GLint available = 0;
        glGetQueryObjectiv(m_queries[s], GL_QUERY_RESULT_AVAILABLE, &available);
        if (!available) continue;
        GLuint64 ns = 0;
        glGetQueryObjectui64v(m_queries[s], GL_QUERY_RESULT, &ns);
        m_pending[s] = false;
        latest = static_cast<double>(ns) * 1e-6;
    }
    return latest;
}

}  // namespace slf
