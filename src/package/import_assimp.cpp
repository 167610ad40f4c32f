// Scene import through Assimp (Open Asset Import Library 5.2): FBX, COLLADA, OBJ, PLY and the
// other formats it reads, into the same ImportedScene as the glTF reader (importer.h).
//
// Axes: FBX's GlobalSettings (UpAxis, UpAxisSign, FrontAxis, FrontAxisSign, CoordAxis,
// CoordAxisSign: Autodesk FBX SDK, FbxAxisSystem) are exposed by Assimp as scene metadata and
// are applied here, as is UnitScaleFactor (centimetres per file unit); Assimp itself applies
// neither (without aiProcess_GlobalScale). COLLADA's <up_axis> and <unit> are already applied by
// Assimp's loader (its result is +y up, metres). Every other format is taken as +y up, metres.
// Materials: the metallic-roughness keys when present (AI_MATKEY_BASE_COLOR, METALLIC_FACTOR,
// ROUGHNESS_FACTOR), else the diffuse colour and a roughness from the Phong exponent (B. Walter
// et al. 2007, "Microfacet Models for Refraction through Rough Surfaces": alpha = sqrt(2 / (n + 2))).
#include "slf/package/importer.h"

#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/core/image.h"
#include "slf/scene/gltf_reader.h"

#include <assimp/Importer.hpp>
#include <assimp/importerdesc.h>
#include <assimp/material.h>
#include <assimp/metadata.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr float kCentimetre = 0.01f;
constexpr float kDefaultAspect = 16.0f / 9.0f;  // a camera without one: 1280 x 720

std::string lower_extension(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

Transform transform_of(const aiMatrix4x4& m) {
    Transform t;
    t.linear << m.a1, m.a2, m.a3, m.b1, m.b2, m.b3, m.c1, m.c2, m.c3;
    t.translation = Vec3f(m.a4, m.b4, m.c4);
    return t;
}

Vec3f vec(const aiVector3D& v) { return Vec3f(v.x, v.y, v.z); }
Vec3f colour(const aiColor3D& c) { return Vec3f(c.r, c.g, c.b); }

bool metadata_number(const aiScene* scene, const char* key, double& value) {
    if (!scene->mMetaData) return false;
    const aiMetadata& m = *scene->mMetaData;
    int32_t i = 0;
    float f = 0;
    double d = 0;
    uint64_t u = 0;
    if (m.Get(key, i)) value = i;
    else if (m.Get(key, f)) value = f;
    else if (m.Get(key, d)) value = d;
    else if (m.Get(key, u)) value = static_cast<double>(u);
    else return false;
    return true;
}

// The project frame from the file's: FBX axis metadata when present (its axes are right = coord,
// up, front = towards the viewer, a +y-up frame after reordering), else +y up; then metres.
Transform project_from_file(const aiScene* scene, const std::string& where, std::vector<std::string>& notes) {
    double up = 1, up_sign = 1, front = 2, front_sign = 1, coord = 0, coord_sign = 1, unit_cm = 0;
    const bool axes = metadata_number(scene, "UpAxis", up) && metadata_number(scene, "UpAxisSign", up_sign) &&
                      metadata_number(scene, "FrontAxis", front) && metadata_number(scene, "FrontAxisSign", front_sign) &&
                      metadata_number(scene, "CoordAxis", coord) && metadata_number(scene, "CoordAxisSign", coord_sign);
    Eigen::Matrix3f canonical = Eigen::Matrix3f::Identity();  // rows: right, up, front in file coordinates
    if (axes) {
        auto axis = [&](double a, double sign) -> Eigen::RowVector3f {
            const int k = static_cast<int>(a);
            if (k < 0 || k > 2) throw Error(where, "FBX axis indices 0, 1 or 2", fmt::format("{}", a));
            Eigen::RowVector3f r = Eigen::RowVector3f::Zero();
            r[k] = sign < 0 ? -1.0f : 1.0f;
            return r;
        };
        canonical.row(0) = axis(coord, coord_sign);
        canonical.row(1) = axis(up, up_sign);
        canonical.row(2) = axis(front, front_sign);
        if (std::abs(canonical.determinant()) < 0.5f)
            throw Error(where, "three distinct FBX axes (UpAxis, FrontAxis, CoordAxis)", fmt::format("{}, {}, {}", up, front, coord));
        notes.push_back(fmt::format("{}: axes from the file: up {}{}, front {}{}, right {}{}", where, up_sign < 0 ? "-" : "+",
                                    "xyz"[static_cast<int>(up)], front_sign < 0 ? "-" : "+", "xyz"[static_cast<int>(front)],
                                    coord_sign < 0 ? "-" : "+", "xyz"[static_cast<int>(coord)]));
    }
    float scale = 1;
    if (metadata_number(scene, "UnitScaleFactor", unit_cm) && unit_cm > 0) {
        scale = static_cast<float>(unit_cm) * kCentimetre;
        notes.push_back(fmt::format("{}: UnitScaleFactor {} (cm per unit): lengths x {}", where, unit_cm, scale));
    }
    Transform t;
    t.linear = z_up_from_y_up() * canonical * scale;
    return t;
}

MetallicRoughness assimp_material(const aiMaterial* m) {
    MetallicRoughness p;
    aiColor3D c;
    float f = 0;
    p.base_colour = Vec3f::Constant(0.8f);
    if (m->Get(AI_MATKEY_BASE_COLOR, c) == aiReturn_SUCCESS) p.base_colour = colour(c);
    else if (m->Get(AI_MATKEY_COLOR_DIFFUSE, c) == aiReturn_SUCCESS) p.base_colour = colour(c);
    p.metallic = m->Get(AI_MATKEY_METALLIC_FACTOR, f) == aiReturn_SUCCESS ? f : 0.0f;
    if (m->Get(AI_MATKEY_ROUGHNESS_FACTOR, f) == aiReturn_SUCCESS) p.perceptual_roughness = f;
    else if (m->Get(AI_MATKEY_SHININESS, f) == aiReturn_SUCCESS && f > 0) p.perceptual_roughness = std::sqrt(std::sqrt(2 / (f + 2)));
    else p.perceptual_roughness = 1;
    if (m->Get(AI_MATKEY_COLOR_EMISSIVE, c) == aiReturn_SUCCESS) p.emission = colour(c);
    if (m->Get(AI_MATKEY_EMISSIVE_INTENSITY, f) == aiReturn_SUCCESS) p.emission *= f;
    return p;
}

struct AssimpReader {
    const aiScene* scene;
    std::string file;
    ImportedScene& out;
    std::set<std::string> object_names, light_names, camera_names;
    std::map<std::string, Transform> world_of_node;  // by name, for lights and cameras
    // Kept texture images by the material's texture path: out.images index and decoded (sRGB).
    std::map<std::string, std::pair<int, std::shared_ptr<const TextureImage>>> images;
    std::set<std::string> image_files;  // lower-case names used
};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

WrapMode wrap_of(int mode) {
    switch (mode) {
    case aiTextureMapMode_Clamp: return WrapMode::ClampToEdge;
    case aiTextureMapMode_Mirror: return WrapMode::MirroredRepeat;
    default: return WrapMode::Repeat;
    }
}

// The material's first texture of `type` (an embedded one, "*N" or by name, or a file beside the
// scene file), decoded (sRGB) and kept; none when the material has no such texture. Throws naming
// the material and the file when the file is missing or unreadable, not an image or too large.
ImportedTexture assimp_texture(AssimpReader& r, const aiMaterial* m, aiTextureType type, const std::string& where,
                               std::shared_ptr<const TextureImage>& image) {
    ImportedTexture t;
    image = nullptr;
    if (m->GetTextureCount(type) == 0) return t;
    aiString path;
    aiTextureMapping mapping = aiTextureMapping_UV;
    unsigned uv_index = 0;
    aiTextureMapMode modes[2] = {aiTextureMapMode_Wrap, aiTextureMapMode_Wrap};
    if (m->GetTexture(type, 0, &path, &mapping, &uv_index, nullptr, nullptr, modes) != aiReturn_SUCCESS) return t;
    const std::string at = fmt::format("{}, material '{}', texture '{}'", where, m->GetName().C_Str(), path.C_Str());
    if (mapping != aiTextureMapping_UV || uv_index != 0) {
        r.out.warnings.push_back(at + ": not mapped by the first uv set, ignored");
        return t;
    }
    auto it = r.images.find(path.C_Str());
    if (it == r.images.end()) {
        std::vector<std::uint8_t> bytes;
        std::string name;
        if (const aiTexture* e = r.scene->GetEmbeddedTexture(path.C_Str())) {
            if (e->mHeight == 0) {  // compressed: mWidth bytes of a file
                const auto* b = reinterpret_cast<const std::uint8_t*>(e->pcData);
                bytes.assign(b, b + e->mWidth);
                name = fs::path(e->mFilename.length ? e->mFilename.C_Str() : "embedded").stem().string() + "." +
                       (e->achFormatHint[0] ? std::string(e->achFormatHint) : std::string("png"));
            } else {  // uncompressed texels (BGRA)
                Image8 img(static_cast<int>(e->mWidth), static_cast<int>(e->mHeight));
                for (unsigned y = 0; y < e->mHeight; ++y)
                    for (unsigned x = 0; x < e->mWidth; ++x) {
                        const aiTexel& p = e->pcData[y * e->mWidth + x];
                        img.at(static_cast<int>(x), static_cast<int>(y)) = {p.r, p.g, p.b};
                    }
                bytes = encode_png(img);
                name = "embedded.png";
            }
        } else {
            std::string rel = path.C_Str();
            std::replace(rel.begin(), rel.end(), '\\', '/');
            fs::path file = fs::path(rel).is_absolute() ? fs::path(rel) : fs::path(r.file).parent_path() / rel;
            std::error_code ec;
            if (!fs::is_regular_file(file, ec))
                throw Error(at, "an existing image file", fmt::format("no such file '{}'", file.string()));
            std::ifstream in(file, std::ios::binary);
            bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
            if (in.bad()) throw Error(at, "a readable image file", fmt::format("'{}' cannot be read", file.string()));
            name = file.filename().string();
        }
        auto decoded = std::make_shared<const TextureImage>(decode_texture_image(bytes.data(), bytes.size(), ColourSpace::Srgb, at));
        fs::path np(name);
        std::string stem = portable_file_name(np.stem().string()), ext = lower(np.extension().string());
        if (stem.empty() || stem[0] == '.') stem = "_" + stem;
        std::string file_name = stem + ext;
        for (int k = 1; r.image_files.count(lower(file_name)); ++k) file_name = fmt::format("{}-{}{}", stem, k, ext);
        r.image_files.insert(lower(file_name));
        r.out.images.push_back({file_name, std::move(bytes)});
        it = r.images.emplace(path.C_Str(), std::make_pair(static_cast<int>(r.out.images.size()) - 1, decoded)).first;
    }
    t.image = it->second.first;
    image = it->second.second;
    t.wrap_s = wrap_of(modes[0]), t.wrap_t = wrap_of(modes[1]);
    return t;
}

std::string node_label(const aiNode* n) { return fmt::format("node '{}'", n->mName.C_Str()); }

void read_mesh(AssimpReader& r, const aiNode* node, unsigned mesh_index, std::size_t k, const Transform& world) {
    if (mesh_index >= r.scene->mNumMeshes)
        throw Error(fmt::format("{}: {}", r.file, node_label(node)), fmt::format("mesh indices below {}", r.scene->mNumMeshes),
                    std::to_string(mesh_index));
    const aiMesh* m = r.scene->mMeshes[mesh_index];
    ImportedObject o;
    o.origin = fmt::format("{}, mesh '{}' ({})", node_label(node), m->mName.C_Str(), mesh_index);
    const std::string where = fmt::format("{}: {}", r.file, o.origin);
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
        const aiFace& face = m->mFaces[f];
        if (face.mNumIndices != 3)
            throw Error(where, "triangle faces",
                        fmt::format("a face of {} vertices ({})", face.mNumIndices,
                                    face.mNumIndices == 1   ? "a point"
                                    : face.mNumIndices == 2 ? "a line"
                                                            : "a polygon"));
        std::array<std::uint32_t, 3> t{};
        for (int c = 0; c < 3; ++c) {
            t[static_cast<std::size_t>(c)] = face.mIndices[c];
            if (face.mIndices[c] >= m->mNumVertices)
                throw Error(where, fmt::format("vertex indices below {}", m->mNumVertices), std::to_string(face.mIndices[c]));
        }
        o.mesh.triangles.push_back(t);
    }
    if (o.mesh.triangles.empty()) {
        r.out.warnings.push_back(where + ": no triangles, skipped");
        return;
    }
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
        const Vec3f p = vec(m->mVertices[v]);
        if (!p.allFinite())
            throw Error(where, "finite vertex positions", fmt::format("({}, {}, {}) at vertex {}", p.x(), p.y(), p.z(), v));
        o.mesh.positions.push_back(p);
    }
    if (m->HasNormals()) {
        bool good = true;
        for (unsigned v = 0; v < m->mNumVertices; ++v) good &= vec(m->mNormals[v]).allFinite() && vec(m->mNormals[v]).norm() > 0;
        if (good)
            for (unsigned v = 0; v < m->mNumVertices; ++v) o.mesh.normals.push_back(vec(m->mNormals[v]).normalized());
    }
    auto uv_set = [&](unsigned channel) {
        std::vector<Vec2f> uvs;
        if (!m->HasTextureCoords(channel) || m->mNumUVComponents[channel] < 2) return uvs;
        for (unsigned v = 0; v < m->mNumVertices; ++v) uvs.emplace_back(m->mTextureCoords[channel][v].x, m->mTextureCoords[channel][v].y);
        return uvs;
    };
    o.uv0 = uv_set(0);
    o.uv1 = uv_set(1);
    if (!(std::abs(world.linear.determinant()) > 1e-30f)) {
        r.out.warnings.push_back(where + ": a singular (zero-scale) world transform, skipped");
        return;
    }
    transform_mesh(o.mesh, world);
    if (!o.mesh.has_normals()) compute_vertex_normals(o.mesh);
    MetallicRoughness mr;
    ImportedTexture base_texture, emissive, normal;
    Vec3f base_factor = Vec3f::Ones(), emission_factor = Vec3f::Zero();
    if (m->mMaterialIndex < r.scene->mNumMaterials) {
        const aiMaterial* am = r.scene->mMaterials[m->mMaterialIndex];
        mr = assimp_material(am);
        base_factor = mr.base_colour, emission_factor = mr.emission;
        std::shared_ptr<const TextureImage> image;
        base_texture = assimp_texture(r, am, aiTextureType_BASE_COLOR, where, image);
        if (!base_texture.kept()) base_texture = assimp_texture(r, am, aiTextureType_DIFFUSE, where, image);
        if (image) mr.base_colour = mr.base_colour.cwiseProduct(image->mean());
        emissive = assimp_texture(r, am, aiTextureType_EMISSIVE, where, image);
        if (image) {
            // A texture with a black (unset) emissive colour: the texture alone.
            if (!(emission_factor.maxCoeff() > 0)) emission_factor = Vec3f::Ones();
            mr.emission = emission_factor.cwiseProduct(image->mean());
        }
        // A tangent-space normal map (FBX NormalMap, OBJ norm; OBJ bump maps are heights, not read).
        normal = assimp_texture(r, am, aiTextureType_NORMALS, where, image);
        normal.factor = Vec3f::Ones();
    }
    o.material = material_from_metallic_roughness(mr);
    o.slf = !is_pure_emitter(mr);
    if (!o.uv0.empty()) {  // Assimp's uvs have v up (OpenGL); material uvs are v down (glTF)
        std::vector<Vec2f> flipped = o.uv0;
        for (auto& uv : flipped) uv.y() = 1 - uv.y();
        std::swap(o.uv0, flipped);
        keep_textures(o, mr, base_factor, emission_factor, base_texture, emissive, where, r.out.warnings);
        keep_material_maps(o, base_factor, ImportedTexture{}, normal, where, r.out.warnings);
        std::swap(o.uv0, flipped);
    } else {
        keep_textures(o, mr, base_factor, emission_factor, base_texture, emissive, where, r.out.warnings);
        keep_material_maps(o, base_factor, ImportedTexture{}, normal, where, r.out.warnings);
    }
    const std::string base = node->mName.length ? node->mName.C_Str() : m->mName.C_Str();
    const std::string stem = node->mNumMeshes > 1 ? fmt::format("{}:{}", base.empty() ? "node" : base, k) : base;
    o.name = unique_name(r.object_names, stem, "node");
    r.out.objects.push_back(std::move(o));
}

void read_nodes(AssimpReader& r, const Transform& root) {
    std::vector<std::pair<const aiNode*, Transform>> stack{{r.scene->mRootNode, root}};
    while (!stack.empty()) {
        auto [node, parent] = stack.back();
        stack.pop_back();
        const Transform world = parent * transform_of(node->mTransformation);
        r.world_of_node.emplace(node->mName.C_Str(), world);
        for (unsigned k = 0; k < node->mNumMeshes; ++k) read_mesh(r, node, node->mMeshes[k], k, world);
        for (unsigned c = node->mNumChildren; c-- > 0;) stack.emplace_back(node->mChildren[c], world);
    }
}

const Transform* node_world(const AssimpReader& r, const aiString& name, const std::string& what) {
    auto it = r.world_of_node.find(name.C_Str());
    if (it == r.world_of_node.end()) {
        r.out.warnings.push_back(fmt::format("{}: {} '{}' has no node, skipped", r.file, what, name.C_Str()));
        return nullptr;
    }
    return &it->second;
}

Vec3f unit_or_zero(const Vec3f& v) {
    const float n = v.norm();
    return n > 0 && std::isfinite(n) ? Vec3f(v / n) : Vec3f::Zero();
}

void read_lights(AssimpReader& r) {
    for (unsigned i = 0; i < r.scene->mNumLights; ++i) {
        const aiLight* al = r.scene->mLights[i];
        const Transform* world = node_world(r, al->mName, "light");
        if (!world) continue;
        ImportedLight l;
        l.position = world->point(vec(al->mPosition));
        l.direction = unit_or_zero(world->linear * vec(al->mDirection));
        const Vec3f power = colour(al->mColorDiffuse);  // Assimp folds the intensity into the colour
        switch (al->mType) {
        case aiLightSource_POINT: l.type = ImportedLight::Type::Point, l.intensity = power; break;
        case aiLightSource_SPOT:
            l.type = ImportedLight::Type::Spot, l.intensity = power;
            // Full cone angles (FBX InnerAngle / OuterAngle, COLLADA falloff_angle) -> half-angles.
            l.inner_cone_deg = degrees(al->mAngleInnerCone) / 2;
            l.outer_cone_deg = degrees(al->mAngleOuterCone) / 2;
            break;
        case aiLightSource_DIRECTIONAL: l.type = ImportedLight::Type::Directional, l.irradiance = power; break;
        default:
            r.out.warnings.push_back(fmt::format("{}: light '{}' of Assimp type {} skipped (only point, spot, directional)", r.file,
                                                 al->mName.C_Str(), static_cast<int>(al->mType)));
            continue;
        }
        if (l.type != ImportedLight::Type::Point && l.direction.isZero()) {
            r.out.warnings.push_back(fmt::format("{}: light '{}' has a degenerate direction, skipped", r.file, al->mName.C_Str()));
            continue;
        }
        l.name = unique_name(r.light_names, al->mName.C_Str(), fmt::format("light{}", i));
        r.out.lights.push_back(l);
    }
}

void read_cameras(AssimpReader& r, bool full_angle_fov) {
    for (unsigned i = 0; i < r.scene->mNumCameras; ++i) {
        const aiCamera* ac = r.scene->mCameras[i];
        if (ac->mOrthographicWidth > 0) {
            r.out.warnings.push_back(
                fmt::format("{}: orthographic camera '{}' skipped (only perspective cameras)", r.file, ac->mName.C_Str()));
            continue;
        }
        const Transform* world = node_world(r, ac->mName, "camera");
        if (!world) continue;
        const Vec3f forward = unit_or_zero(world->linear * vec(ac->mLookAt)), up = unit_or_zero(world->linear * vec(ac->mUp));
        if (forward.isZero() || !(forward.cross(up).norm() > 1e-3f)) {
            r.out.warnings.push_back(fmt::format("{}: camera '{}' has a degenerate orientation, skipped", r.file, ac->mName.C_Str()));
            continue;
        }
        const float hfov = full_angle_fov ? ac->mHorizontalFOV : 2 * ac->mHorizontalFOV;  // radians, full
        const float aspect = ac->mAspect > 0 ? ac->mAspect : kDefaultAspect;
        const float yfov_deg = degrees(2 * std::atan(std::tan(hfov / 2) / aspect));
        SceneCamera c = camera_looking(world->point(vec(ac->mPosition)), forward, up, yfov_deg, aspect);
        c.name = unique_name(r.camera_names, ac->mName.C_Str(), fmt::format("camera{}", i));
        r.out.cameras.push_back(c);
    }
}

// Assimp's ASCII PLY reader takes a number it cannot parse ("nan", "inf") as something finite
// without a word: the vertex element's scalar properties are checked here first, so that a
// non-finite or unreadable one is refused with its vertex (0-based, as PLY faces count) and line.
void check_ascii_ply_numbers(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return;
    struct Element {
        std::string name;
        std::size_t count = 0;
        bool lists = false;  // has list properties: its lines are not checked
    };
    std::vector<Element> elements;
    std::size_t line_number = 1;
    bool ascii = false;
    while (std::getline(in, line)) {
        ++line_number;
        std::istringstream words(line);
        std::string word;
        words >> word;
        if (word == "format") {
            words >> word;
            ascii = word == "ascii";
        } else if (word == "element") {
            Element e;
            words >> e.name >> e.count;
            elements.push_back(e);
        } else if (word == "property" && !elements.empty()) {
            words >> word;
            elements.back().lists |= word == "list";
        } else if (word == "end_header") {
            break;
        }
    }
    if (!ascii) return;
    for (const Element& e : elements) {
        for (std::size_t i = 0; i < e.count && std::getline(in, line); ++i) {
            ++line_number;
            if (e.name != "vertex" || e.lists) continue;
            std::istringstream words(line);
            for (std::string token; words >> token;) {
                char* stop = nullptr;
                const double value = std::strtod(token.c_str(), &stop);
                const bool decimal = token.find_first_not_of("0123456789+-.eE") == std::string::npos;
                if (!decimal || stop != token.c_str() + token.size() || !std::isfinite(value) ||
                    std::abs(value) > double(std::numeric_limits<float>::max()))
                    throw Error(path.string(), "finite vertex properties",
                                fmt::format("'{}' at vertex {} (line {})", token, i, line_number));
            }
        }
        if (e.name == "vertex") return;
    }
}

}  // namespace

ImportedScene read_assimp(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(path.string(), "an existing scene file", "no such file");
    if (lower_extension(path) == ".ply") check_ascii_ply_numbers(path);
    if (lower_extension(path) == ".obj") check_obj_numbers(path);
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path.string(),
                                             aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure);
    if (!scene || !scene->mRootNode) {
        std::string why = importer.GetErrorString();
        if (why.empty()) why = "no scene";
        throw Error(path.string(), "a scene file Assimp can read (FBX, COLLADA, OBJ, PLY, ...)", why);
    }
    ImportedScene out;
    out.source = path;
    const std::string ext = lower_extension(path);
    const size_t importer_index = importer.GetImporterIndex(ext.c_str());
    const aiImporterDesc* desc = importer_index != static_cast<size_t>(-1) ? importer.GetImporterInfo(importer_index) : nullptr;
    out.format = desc ? desc->mName : "Assimp";
    AssimpReader r{scene, path.string(), out, {}, {}, {}, {}, {}, {}};
    read_nodes(r, project_from_file(scene, r.file, out.warnings));
    read_lights(r);
    // aiCamera::mHorizontalFOV is documented as the half angle, but the FBX and COLLADA loaders
    // store the file's full horizontal angle there.
    read_cameras(r, ext == ".fbx" || ext == ".dae");
    return out;
}

}  // namespace slf
