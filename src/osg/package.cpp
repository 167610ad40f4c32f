// osgSLF::read_package: a scene package (slf/package_format/manifest.h) as an OSG group -- the objects
// with their SLF material, the surfaces without an SLF and the quad emitters with constant
// radiance, as slf render draws a package.
#include "osgSLF/osgSLF.h"

#include "object_data.h"

#include "slf/core/error.h"
#include "slf/package_format/manifest.h"

#include <osg/Geode>
#include <osg/MatrixTransform>
#include <osg/ValueObject>

#include <stdexcept>

namespace osgSLF {

namespace detail {
osg::ref_ptr<osg::Geode> emissive_geode(const MeshArrays& m, const osg::Vec3& radiance, const std::string& name);
}

namespace {

osg::Vec3 vec(const slf::Vec3f& v) { return {v.x(), v.y(), v.z()}; }
std::array<float, 3> arr(const slf::Vec3f& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

osg::ref_ptr<osg::Group> read_package(const std::string& folder, const Options& options) {
    slf::PackageManifest m;
    try {
        m = slf::read_package(folder);
    } catch (const slf::Error& e) {
        throw std::runtime_error(e.what());
    }
    osg::ref_ptr<osg::Group> root = new osg::Group;
    root->setName(m.folder.string());
    root->setUserValue("slf_environment", vec(m.environment));
    for (const auto& o : m.objects) {
        osg::ref_ptr<osg::MatrixTransform> t = new osg::MatrixTransform;  // identity: world-space meshes
        t->setName(o.name);
        t->addChild(create_object(o.slfc.string(), o.mesh.string(), options).get());
        // Added to the reconstructed radiance as slf render adds it: the object's own emission, and
        // for a planar mirror its fraction x its mean reflected radiance (no reflection pass here).
        slf::Vec3f added = o.material.emission;
        if (o.planar_mirror) added += o.material.mirror * o.planar_mirror->mean_reflected;
        if (o.mirror_probe) added += o.material.mirror * o.mirror_probe->mean_reflected;
        t->getOrCreateStateSet()->addUniform(new osg::Uniform("u_emission", vec(added)));
        root->addChild(t.get());
    }
    for (const auto& s : m.surfaces) root->addChild(create_emissive(s.mesh.string(), vec(s.emission)).get());
    for (const auto& l : m.lights)
        root->addChild(
            detail::emissive_geode(detail::quad_mesh(arr(l.corner), arr(l.edge_u), arr(l.edge_v)), vec(l.radiance), l.name).get());
    return root;
}

}  // namespace osgSLF
