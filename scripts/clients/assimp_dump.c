/* Load a file through assimp's C API and write what assimp gives, as it gives it, to a
 * small binary dump that scripts/clients/assimp_check.py reads (and builds this with:
 * gcc -O2 -o assimp_dump assimp_dump.c -lassimp, Debian's libassimp-dev).
 *
 *   assimp_dump FLAGS FILE OUT.dump
 *
 * FLAGS: "none", or post-processing steps joined by '|' by their names in assimp's
 * postprocess.h without the aiProcess_ prefix ("Triangulate|JoinIdenticalVertices"), or
 * a preset ("TargetRealtime_MaxQuality"). assimp's log (warnings and errors) goes to stderr.
 *
 * The dump, little-endian: "AIDUMP1\0"; u32 version major, minor, patch; u32 flags;
 * then meshes, materials, the node tree and the animations, each a u32 count and its items
 * (see write_* below: strings are u32 length + bytes, positions float32, times float64).
 */
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/version.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static FILE *out;

static void u32(uint32_t v) { fwrite(&v, 4, 1, out); }
static void f32(float v) { fwrite(&v, 4, 1, out); }
static void f64(double v) { fwrite(&v, 8, 1, out); }
static void str(const struct aiString *s) { u32(s->length); fwrite(s->data, 1, s->length, out); }
static void vec3s(const struct aiVector3D *v, unsigned n) {
    for (unsigned i = 0; i < n; i++) { f32(v[i].x); f32(v[i].y); f32(v[i].z); }
}

static const struct { const char *name; unsigned flag; } FLAGS[] = {
    {"CalcTangentSpace", aiProcess_CalcTangentSpace}, {"JoinIdenticalVertices", aiProcess_JoinIdenticalVertices},
    {"MakeLeftHanded", aiProcess_MakeLeftHanded}, {"Triangulate", aiProcess_Triangulate},
    {"GenNormals", aiProcess_GenNormals}, {"GenSmoothNormals", aiProcess_GenSmoothNormals},
    {"SplitLargeMeshes", aiProcess_SplitLargeMeshes}, {"PreTransformVertices", aiProcess_PreTransformVertices},
    {"LimitBoneWeights", aiProcess_LimitBoneWeights}, {"ValidateDataStructure", aiProcess_ValidateDataStructure},
    {"ImproveCacheLocality", aiProcess_ImproveCacheLocality},
    {"RemoveRedundantMaterials", aiProcess_RemoveRedundantMaterials}, {"SortByPType", aiProcess_SortByPType},
    {"FindDegenerates", aiProcess_FindDegenerates}, {"FindInvalidData", aiProcess_FindInvalidData},
    {"GenUVCoords", aiProcess_GenUVCoords}, {"TransformUVCoords", aiProcess_TransformUVCoords},
    {"FindInstances", aiProcess_FindInstances}, {"OptimizeMeshes", aiProcess_OptimizeMeshes},
    {"OptimizeGraph", aiProcess_OptimizeGraph}, {"FlipUVs", aiProcess_FlipUVs},
    {"FlipWindingOrder", aiProcess_FlipWindingOrder}, {"GlobalScale", aiProcess_GlobalScale},
    {"ConvertToLeftHanded", aiProcess_ConvertToLeftHanded},
    {"TargetRealtime_Fast", aiProcessPreset_TargetRealtime_Fast},
    {"TargetRealtime_Quality", aiProcessPreset_TargetRealtime_Quality},
    {"TargetRealtime_MaxQuality", aiProcessPreset_TargetRealtime_MaxQuality},
};

static int parse_flags(const char *text, unsigned *flags) {
    *flags = 0;
    if (strcmp(text, "none") == 0) return 1;
    char *copy = strdup(text), *save = NULL;
    for (char *name = strtok_r(copy, "|", &save); name; name = strtok_r(NULL, "|", &save)) {
        size_t i, n = sizeof FLAGS / sizeof FLAGS[0];
        for (i = 0; i < n && strcmp(FLAGS[i].name, name) != 0; i++) {}
        if (i == n) { fprintf(stderr, "assimp_dump: unknown flag %s\n", name); free(copy); return 0; }
        *flags |= FLAGS[i].flag;
    }
    free(copy);
    return 1;
}

/* A mesh: name, material, primitive types, vertices (and normals, first UVs), faces,
 * morphing method and anim meshes (name, weight, their vertices). */
static void write_mesh(const struct aiMesh *m) {
    str(&m->mName); u32(m->mMaterialIndex); u32(m->mPrimitiveTypes); u32(m->mNumVertices);
    vec3s(m->mVertices, m->mNumVertices);
    u32(m->mNormals != NULL); if (m->mNormals) vec3s(m->mNormals, m->mNumVertices);
    u32(m->mTextureCoords[0] != NULL); if (m->mTextureCoords[0]) vec3s(m->mTextureCoords[0], m->mNumVertices);
    u32(m->mNumFaces);
    for (unsigned f = 0; f < m->mNumFaces; f++) {
        u32(m->mFaces[f].mNumIndices);
        for (unsigned i = 0; i < m->mFaces[f].mNumIndices; i++) u32(m->mFaces[f].mIndices[i]);
    }
    u32(m->mMethod); u32(m->mNumAnimMeshes);
    for (unsigned a = 0; a < m->mNumAnimMeshes; a++) {
        const struct aiAnimMesh *am = m->mAnimMeshes[a];
        str(&am->mName); f32(am->mWeight); u32(am->mNumVertices);
        u32(am->mVertices != NULL); if (am->mVertices) vec3s(am->mVertices, am->mNumVertices);
    }
}

/* A node: name, its transformation (row-major, as assimp keeps it), its meshes, its children. */
static void write_node(const struct aiNode *n) {
    str(&n->mName);
    const ai_real *m = &n->mTransformation.a1;
    for (int i = 0; i < 16; i++) f32((float)m[i]);
    u32(n->mNumMeshes);
    for (unsigned i = 0; i < n->mNumMeshes; i++) u32(n->mMeshes[i]);
    u32(n->mNumChildren);
    for (unsigned i = 0; i < n->mNumChildren; i++) write_node(n->mChildren[i]);
}

/* An animation: name, duration, ticks a second, node channels (position, rotation (w x y z)
 * and scaling keys, pre and post state), mesh channels (counted), morph channels (each key's
 * time, target indices and weights). */
static void write_animation(const struct aiAnimation *a) {
    str(&a->mName); f64(a->mDuration); f64(a->mTicksPerSecond); u32(a->mNumChannels);
    for (unsigned c = 0; c < a->mNumChannels; c++) {
        const struct aiNodeAnim *ch = a->mChannels[c];
        str(&ch->mNodeName);
        u32(ch->mNumPositionKeys);
        for (unsigned k = 0; k < ch->mNumPositionKeys; k++) { f64(ch->mPositionKeys[k].mTime); vec3s(&ch->mPositionKeys[k].mValue, 1); }
        u32(ch->mNumRotationKeys);
        for (unsigned k = 0; k < ch->mNumRotationKeys; k++) {
            const struct aiQuaternion *q = &ch->mRotationKeys[k].mValue;
            f64(ch->mRotationKeys[k].mTime); f32(q->w); f32(q->x); f32(q->y); f32(q->z);
        }
        u32(ch->mNumScalingKeys);
        for (unsigned k = 0; k < ch->mNumScalingKeys; k++) { f64(ch->mScalingKeys[k].mTime); vec3s(&ch->mScalingKeys[k].mValue, 1); }
        u32(ch->mPreState); u32(ch->mPostState);
    }
    u32(a->mNumMeshChannels);
    u32(a->mNumMorphMeshChannels);
    for (unsigned c = 0; c < a->mNumMorphMeshChannels; c++) {
        const struct aiMeshMorphAnim *ch = a->mMorphMeshChannels[c];
        str(&ch->mName); u32(ch->mNumKeys);
        for (unsigned k = 0; k < ch->mNumKeys; k++) {
            const struct aiMeshMorphKey *key = &ch->mKeys[k];
            f64(key->mTime); u32(key->mNumValuesAndWeights);
            for (unsigned i = 0; i < key->mNumValuesAndWeights; i++) u32(key->mValues[i]);
            for (unsigned i = 0; i < key->mNumValuesAndWeights; i++) f64(key->mWeights[i]);
        }
    }
}

int main(int argc, char **argv) {
    unsigned flags;
    if (argc != 4 || !parse_flags(argv[1], &flags)) {
        fprintf(stderr, "usage: assimp_dump FLAGS FILE OUT.dump\n");
        return 2;
    }
    struct aiLogStream log = aiGetPredefinedLogStream(aiDefaultLogStream_STDERR, NULL);
    aiAttachLogStream(&log);
    const struct aiScene *scene = aiImportFile(argv[2], flags);
    if (!scene) {
        fprintf(stderr, "assimp_dump: assimp could not load %s: %s\n", argv[2], aiGetErrorString());
        return 1;
    }
    out = fopen(argv[3], "wb");
    if (!out) { perror(argv[3]); return 1; }
    fwrite("AIDUMP1\0", 1, 8, out);
    u32(aiGetVersionMajor()); u32(aiGetVersionMinor()); u32(aiGetVersionPatch()); u32(flags);
    u32(scene->mNumMeshes);
    for (unsigned i = 0; i < scene->mNumMeshes; i++) write_mesh(scene->mMeshes[i]);
    u32(scene->mNumMaterials);
    for (unsigned i = 0; i < scene->mNumMaterials; i++) {
        struct aiString name = {0};
        aiGetMaterialString(scene->mMaterials[i], AI_MATKEY_NAME, &name);
        str(&name);
    }
    write_node(scene->mRootNode);
    u32(scene->mNumAnimations);
    for (unsigned i = 0; i < scene->mNumAnimations; i++) write_animation(scene->mAnimations[i]);
    int failed = ferror(out) | fclose(out);
    aiReleaseImport(scene);
    aiDetachAllLogStreams();
    return failed ? 1 : 0;
}
