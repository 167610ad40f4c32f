// slf view on a scene package when slfkit is built without the package module.
#include "viewer.h"

#include "slf/core/error.h"

namespace slf::viewer {

int run_package(const ViewerOptions& o) {
    throw Error(o.slfc.string(), "a compressed SLF (.slfc): this slf was built without the package module", "a scene package");
}

}  // namespace slf::viewer
