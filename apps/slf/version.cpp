// slf --version [--gl]: the slfkit version and the versions of the libraries it was built with
// (compile-time headers; OpenBLAS's runtime configuration string). --gl also opens a headless GL
// context (EGL) and reports its renderer, version and platform.
#include "command.h"

#include <CLI/Version.hpp>
#include <Eigen/Core>
#include <OpenEXR/OpenEXRConfig.h>
#include <assimp/version.h>
#include <embree3/rtcore_config.h>
#include <oneapi/tbb/version.h>

#ifdef SLF_HAVE_RENDER
#include "slf/render/gl_context.h"
#endif

extern "C" char* openblas_get_config(void);

namespace slf::app {

std::string version_text(bool gl) {
    std::string s = fmt::format("slf {}\n", SLF_VERSION);
    s += fmt::format("  Embree {}\n", RTC_VERSION_STRING);
    s += fmt::format("  OpenEXR {}\n", OPENEXR_VERSION_STRING);
    s += fmt::format("  Eigen {}.{}.{}\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
    s += fmt::format("  oneTBB {}\n", TBB_VERSION_STRING);
    std::string blas = openblas_get_config();
    while (!blas.empty() && blas.back() == ' ') blas.pop_back();
    s += fmt::format("  OpenBLAS {}\n", blas.rfind("OpenBLAS ", 0) == 0 ? blas.substr(9) : blas);
    s += fmt::format("  Assimp {}.{}.{}\n", aiGetVersionMajor(), aiGetVersionMinor(), aiGetVersionPatch());
    s += fmt::format("  CLI11 {}\n", CLI11_VERSION);
    s += fmt::format("  fmt {}.{}.{}\n", FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100);
    if (gl) {
#ifdef SLF_HAVE_RENDER
        auto context = create_headless_context();
        s += fmt::format("  GL {}\n", context->info().summary());
#else
        s += "  GL: slf was built without the render module\n";
#endif
    }
    return s;
}

}  // namespace slf::app
