# osg: osgSLF, the OpenSceneGraph node kit (include/osgSLF/osgSLF.h), and the osgDB plugins in
# plugins/osgdb_slf -- the osgEarth / osgOcean layout: the kit's headers and library apart, the
# ReaderWriter its own small plugin target, no OSG types in the core modules.
#
# libosgSLF is a shared library, because osgDB loads the plugin with dlopen and the plugin
# links the kit: it holds position-independent copies of the module sources it needs (the
# modules themselves are static and built without -fPIC, and stay so: none of their objects
# changes). The plugins land in <build>/lib/osgPlugins-<OSG version>/, which OSG searches when
# OSG_LIBRARY_PATH=<build>/lib (README).
find_package(OpenSceneGraph 3.6 QUIET COMPONENTS osg osgDB osgUtil osgViewer OpenThreads)
option(SLF_OSG "Build the OpenSceneGraph node kit osgSLF and its osgDB plugins" ${OPENSCENEGRAPH_FOUND})
if(NOT SLF_OSG)
  message(STATUS "osg: skipped (SLF_OSG off or OpenSceneGraph 3.6 not found)")
  return()
endif()
if(NOT OPENSCENEGRAPH_FOUND)
  message(FATAL_ERROR "SLF_OSG=ON needs OpenSceneGraph 3.6 (Debian: libopenscenegraph-dev; scripts/install-deps.sh)")
endif()
if(NOT TARGET slf_render OR NOT TARGET slf_package)
  message(STATUS "osg: skipped (needs the render and package modules)")
  return()
endif()
pkg_check_modules(OSGSLF_EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_package(OpenGL REQUIRED)

# The module sources the kit needs (object_data.cpp's closure), compiled again with -fPIC.
set(_sources "")
function(_osgslf_add module)
  get_target_property(dir slf_${module} SOURCE_DIR)
  if(ARGN)
    set(files ${ARGN})
  else()
    get_target_property(files slf_${module} SOURCES)
  endif()
  foreach(f IN LISTS files)
    if(NOT IS_ABSOLUTE ${f})
      set(f ${dir}/${f})
    endif()
    list(APPEND _sources ${f})
  endforeach()
  set(_sources ${_sources} PARENT_SCOPE)
endfunction()
_osgslf_add(core)
_osgslf_add(directions)
# The slf module without exr_io_shared.cpp (mpirun's shared read: the plugin needs no MPI).
get_target_property(_slf_files slf_slf SOURCES)
list(REMOVE_ITEM _slf_files exr_io_shared.cpp)
_osgslf_add(slf ${_slf_files})
_osgslf_add(compress compressed_slf.cpp slfc_io.cpp)
_osgslf_add(scene mesh.cpp atlas.cpp)
_osgslf_add(render gl_util.cpp slf_material.cpp texel_geometry.cpp texel_tiles.cpp face_culling.cpp
                   reference_renderer.cpp gpu_mesh.cpp camera.cpp render_settings.cpp tonemap.cpp)
_osgslf_add(package manifest.cpp)

# The shaders embedded again, into this folder (the render module's copy is its own target's).
file(GLOB _shader_files CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag
  ${PROJECT_SOURCE_DIR}/shaders/*.comp ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
set(_shaders_cpp ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp)
add_custom_command(OUTPUT ${_shaders_cpp}
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders -DOUT=${_shaders_cpp}
          -P ${PROJECT_SOURCE_DIR}/src/render/embed_shaders.cmake
  DEPENDS ${_shader_files} ${PROJECT_SOURCE_DIR}/src/render/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders (osgSLF)" VERBATIM)

add_library(osgSLF SHARED object_data.cpp slf_node.cpp package.cpp ${_sources} ${_shaders_cpp})
set_target_properties(osgSLF PROPERTIES POSITION_INDEPENDENT_CODE ON
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(osgSLF PUBLIC ${OPENSCENEGRAPH_INCLUDE_DIRS})
target_link_libraries(osgSLF
  PUBLIC slf_options ${OPENSCENEGRAPH_LIBRARIES}
  PRIVATE Eigen3::Eigen fmt::fmt TBB::tbb Imath::Imath PkgConfig::STB OpenEXR::OpenEXR nlohmann_json::nlohmann_json
          tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF PkgConfig::OSGSLF_EPOXY OpenGL::GL)
if(NOT SLF_FUZZ)  # clang's sanitizer runtimes live in the executable: a shared object leaves them undefined
  target_link_options(osgSLF PRIVATE -Wl,--no-undefined)
endif()
add_library(slf::osg ALIAS osgSLF)

add_subdirectory(${PROJECT_SOURCE_DIR}/plugins/osgdb_slf ${CMAKE_BINARY_DIR}/plugins/osgdb_slf)

# osgslf_render: a package through OSG off-screen to EXR + PNG (tests/osg, scripts/demo.sh).
add_executable(osgslf_render applications/osgslf_render.cpp)
target_link_libraries(osgslf_render PRIVATE osgSLF Eigen3::Eigen fmt::fmt OpenEXR::OpenEXR Imath::Imath)
set_target_properties(osgslf_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
