// Every input the fuzz targets found a fault with (tests/data/fuzz/<target>/, one file each) is
// fed to the same readers again (fuzz/harness.h): each reader call must end in slf::Error --
// the input is bad -- and in nothing else (no other exception; a crash or sanitizer report
// fails the test executable).
#include "harness.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>
#include <map>

#include <unistd.h>

namespace slf {
namespace {

namespace fs = std::filesystem;

using Feed = std::function<void(const std::uint8_t*, std::size_t, const std::function<void(const std::function<void()>&)>&)>;

const std::map<std::string, Feed>& feeds() {
    static const std::map<std::string, Feed> table = {
        {"slf_exr", [](auto d, auto n, auto& r) { fuzz::feed_slf_exr(d, n, r); }},
        {"slfc", [](auto d, auto n, auto& r) { fuzz::feed_slfc(d, n, r); }},
        {"btf_exr", [](auto d, auto n, auto& r) { fuzz::feed_btf_exr(d, n, r); }},
        {"env_map", [](auto d, auto n, auto& r) { fuzz::feed_env_map(d, n, r); }},
        {"projection_cache", [](auto d, auto n, auto& r) { fuzz::feed_projection_cache(d, n, r); }},
        {"checkpoint", [](auto d, auto n, auto& r) { fuzz::feed_checkpoint(d, n, r); }},
        {"fit_checkpoint", [](auto d, auto n, auto& r) { fuzz::feed_fit_checkpoint(d, n, r); }},
        {"scene_json", [](auto d, auto n, auto& r) { fuzz::feed_scene_json(d, n, r); }},
        {"obj", [](auto d, auto n, auto& r) { fuzz::feed_obj(d, n, r); }},
        {"gltf", [](auto d, auto n, auto& r) { fuzz::feed_gltf(d, n, r); }},
        {"directions_json", [](auto d, auto n, auto& r) { fuzz::feed_directions_json(d, n, r); }},
        {"ubo_names", [](auto d, auto n, auto& r) { fuzz::feed_ubo_names(d, n, r); }},
        {"slfscene", [](auto d, auto n, auto& r) { fuzz::feed_slfscene(d, n, r); }},
    };
    return table;
}

TEST(FuzzRegressions, EveryFindingIsAnErrorNow) {
    const fs::path root = SLF_FUZZ_DATA_DIR;
    ASSERT_TRUE(fs::is_directory(root)) << root;
    std::size_t inputs = 0;
    for (const auto& target : fs::directory_iterator(root)) {
        if (!target.is_directory()) continue;
        const std::string name = target.path().filename().string();
        ASSERT_TRUE(feeds().count(name)) << "tests/data/fuzz/" << name << ": no such fuzz target";
        for (const auto& file : fs::directory_iterator(target.path())) {
            std::ifstream in(file.path(), std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(in)), {});
            std::size_t errors = 0;
            feeds().at(name)(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), [&](const std::function<void()>& call) {
                try {
                    call();
                } catch (const Error&) {
                    ++errors;
                } catch (const std::exception& e) {
                    ADD_FAILURE() << file.path() << ": an exception other than slf::Error: " << e.what();
                }
            });
            // A damaged fit checkpoint is not an error: the fit reports it, starts over and succeeds.
            if (name != "fit_checkpoint") {
                EXPECT_GT(errors, 0u) << file.path() << ": accepted without an slf::Error";
            }
            ++inputs;
        }
    }
    EXPECT_GT(inputs, 0u);
}

// The fit_checkpoint target's seeds (fuzz/make_corpus.sh) hold every stage kind of the default
// schedule's fit: subsample, reduced on all rows among candidates (with its stage model) and
// the last reassignment among the carried candidates. Each resumes where it stood.
TEST(FuzzSeeds, FitCheckpointSeedsResumeInEveryStage) {
    const fs::path dir = fs::temp_directory_path() / ("slf_fit_seeds_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fuzz::write_fit_checkpoint_seeds(dir);
    const fuzz::FitFixture& f = fuzz::fit_fixture();
    const FitResult finished = fit_local_pca(f.data, [&] {
        FitOptions o = f.options;
        o.checkpoint.clear();
        return o;
    }());
    ASSERT_EQ(finished.stages.size(), 3u);
    EXPECT_GT(finished.stages[1].iterations, 0u) << "no iteration on all rows among candidates";
    std::size_t seeds = 0;
    for (std::size_t it = 1;; ++it) {
        const fs::path seed = dir / fmt::format("iteration-{:02d}.ckpt", it);
        if (!fs::exists(seed)) break;
        fs::copy_file(seed, f.options.checkpoint, fs::copy_options::overwrite_existing);
        const FitResult r = fit_local_pca(f.data, f.options);
        EXPECT_EQ(r.resumed_iterations, it) << seed;
        EXPECT_EQ(r.model.mean, finished.model.mean) << seed << ": a resumed fit ends where the uninterrupted one does";
        ++seeds;
    }
    EXPECT_EQ(seeds, finished.warm_start_iterations.size() + finished.iterations.size());
    EXPECT_TRUE(fs::exists(dir / "finished.ckpt"));
    fs::remove_all(dir);
}

// fuzz_slf_exr's two idmanifest headers (exr_scan.cpp: OpenEXR 3.1.5 reads the attribute 4 bytes
// past its declared size, and the desynchronised header made it allocate 825 MB and 1.8 GB from
// files of 275 and 2714 bytes, 3.4 s and 11-25 s under ASan): refused by the header scan, by name,
// in one printable line, before OpenEXR reads them.
TEST(FuzzRegressions, IdmanifestHeadersAreRefusedByNameAtOnce) {
    const fs::path dir = fs::path(SLF_FUZZ_DATA_DIR) / "slf_exr";
    for (const char* name : {"idmanifest-825mb-string.exr", "idmanifest-1.8gb-opaque.exr"}) {
        const auto t0 = std::chrono::steady_clock::now();
        std::string message;
        try {
            read_slf_exr(dir / name);
        } catch (const Error& e) {
            message = e.what();
        }
        EXPECT_NE(message.find("without an 'idmanifest' attribute"), std::string::npos) << name << ": " << message;
        EXPECT_TRUE(std::all_of(message.begin(), message.end(), [](char c) { return c >= 0x20 && c < 0x7f; })) << message;
        // Far below the seconds it took; the scan reads a few KB.
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0) << name;
    }
}

}  // namespace
}  // namespace slf
