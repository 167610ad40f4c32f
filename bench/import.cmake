# Scene import of ~1 M-triangle glTF scenes (.glb): tinygltf parse alone vs the whole import
# (lightmaps checked or generated, OBJs + scene JSON written); median of 3 on 2 threads.
slf_add_bench(import SOURCES bench_import.cpp DEPS slf::package TinyGLTF::TinyGLTF)
