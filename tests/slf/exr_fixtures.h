// Hand-made EXR files for the error tests: each breaks one rule of docs/file-formats.md.
#pragma once

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <filesystem>
#include <vector>

namespace slf::test {

// A plain single-part float EXR with the given channels (all set to `value`).
inline void write_plain_exr(const std::filesystem::path& path, int w, int h, const std::vector<const char*>& channels,
                            float value = 0.5f) {
    Imf::Header header(w, h);
    for (const char* c : channels) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    std::vector<float> data(size_t(w) * h, value);
    Imf::OutputFile out(path.c_str(), header);
    Imf::FrameBuffer fb;
    for (const char* c : channels)
        fb.insert(c, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(data.data()), sizeof(float), sizeof(float) * w));
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

}  // namespace slf::test
