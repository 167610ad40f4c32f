// The osgDB plugin of osgSLF: `osgviewer ROOM.slfscene` (a scene package) and
// `osgviewer OBJECT.slfc -O mesh=MESH.obj` (one compressed SLF on its mesh). Options string:
// osgSLF::parse_options (mesh=, shading=, filter=, lod_bias=). Built twice, as osgdb_slfscene
// and osgdb_slfc (osgDB looks a plugin up by the file's extension).
#include "osgSLF/osgSLF.h"

#include <osgDB/FileNameUtils>
#include <osgDB/FileUtils>
#include <osgDB/Registry>

#include <exception>

namespace {

class ReaderWriterSLF final : public osgDB::ReaderWriter {
public:
    ReaderWriterSLF() {
        supportsExtension("slfscene", "slfkit scene package (slf precompute): a folder with scene.json");
        supportsExtension("slfc", "slfkit compressed surface light field (needs -O mesh=PATH)");
        supportsOption("mesh=PATH", ".slfc: the mesh with the SLF's atlas uvs (.obj, .gltf, .glb)");
        supportsOption("shading=texel|fragment", "where the SLF is reconstructed (default texel)");
        supportsOption("filter=nearest|bilinear|trilinear", "spatial filter (default bilinear)");
        supportsOption("lod_bias=X", "added to the level of detail");
    }
    const char* className() const override { return "slfkit surface light fields (osgSLF)"; }

    // osgconv reads its input with osgDB::readRefObjectFile: the node, as for readNode.
    ReadResult readObject(const std::string& file, const osgDB::ReaderWriter::Options* options) const override {
        return readNode(file, options);
    }

    ReadResult readNode(const std::string& file, const osgDB::ReaderWriter::Options* options) const override {
        const std::string ext = osgDB::getLowerCaseFileExtension(file);
        if (!acceptsExtension(ext)) return ReadResult::FILE_NOT_HANDLED;
        // osgDB passes what the user typed; a package is a folder, which findDataFile skips.
        std::string path = file;
        if (!osgDB::fileExists(path)) {
            path = osgDB::findDataFile(file, options);
            if (path.empty())
                return ReadResult("error: " + file + ": expected an existing " + (ext == "slfc" ? "file" : "package folder") +
                                  ", found none");
        }
        try {
            osgSLF::Options o = osgSLF::parse_options(options ? options->getOptionString() : std::string());
            if (ext == "slfscene") {
                if (!o.mesh.empty())
                    return ReadResult("error: osgDB option 'mesh=" + o.mesh + "': expected no mesh with a scene package " + path +
                                      " (its meshes are in it)");
                return ReadResult(osgSLF::read_package(path, o).get());
            }
            if (o.mesh.empty())
                return ReadResult("error: " + path + ": expected the mesh with the SLF's atlas uvs (osgviewer " + file +
                                  " -O mesh=PATH), found no mesh= option");
            return ReadResult(osgSLF::create_object(path, o.mesh, o).get());
        } catch (const std::exception& e) {
            const std::string what = e.what();
            return ReadResult(what.rfind("error:", 0) == 0 ? what : "error: " + what);
        }
    }
};

}  // namespace

// osgdb_<SLF_PLUGIN_NAME>(): the entry point osgDB's static-plugin convention names; the macro
// argument is expanded first (## would paste the macro's name itself).
#define SLF_REGISTER_PLUGIN(name) REGISTER_OSGPLUGIN(name, ReaderWriterSLF)
SLF_REGISTER_PLUGIN(SLF_PLUGIN_NAME)
