# osg: osgSLF, the OpenSceneGraph node kit (include/osgSLF/osgSLF.h), and the osgDB plugins in
# plugins/osgdb_slf -- the osgEarth / osgOcean layout: the kit's headers and library apart, the
# ReaderWriter its own small plugin target, no OSG types in the core modules.
#
# libosgSLF is a shared library, because osgDB loads the plugin with dlopen and the plugin links
# the kit. It links the project's static module libraries, which are position-independent for it
# (CMAKE_POSITION_INDEPENDENT_CODE in the top CMakeLists.txt). The plugins land in
# <build>/lib/osgPlugins-<OSG version>/, which OSG searches when OSG_LIBRARY_PATH=<build>/lib
# (docs/osg.md).
find_package(OpenSceneGraph 3.6 QUIET COMPONENTS osg osgDB osgUtil osgViewer OpenThreads)
option(SLF_OSG "Build the OpenSceneGraph node kit osgSLF and its osgDB plugins" ${OPENSCENEGRAPH_FOUND})
if(NOT SLF_OSG)
  message(STATUS "osg: skipped (SLF_OSG off or OpenSceneGraph 3.6 not found)")
  return()
endif()
if(NOT OPENSCENEGRAPH_FOUND)
  message(FATAL_ERROR "SLF_OSG=ON needs OpenSceneGraph 3.6 (Debian: libopenscenegraph-dev; scripts/install-deps.sh)")
endif()
if(NOT TARGET slf_render OR NOT TARGET slf_package_format)
  message(STATUS "osg: skipped (needs the render and package_format modules)")
  return()
endif()
pkg_check_modules(OSGSLF_EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_package(OpenGL REQUIRED)

add_library(osgSLF SHARED object_data.cpp slf_node.cpp package.cpp)
set_target_properties(osgSLF PROPERTIES POSITION_INDEPENDENT_CODE ON
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(osgSLF PUBLIC ${OPENSCENEGRAPH_INCLUDE_DIRS})
target_link_libraries(osgSLF
  PUBLIC slf_options ${OPENSCENEGRAPH_LIBRARIES}
  PRIVATE slf::render slf::package_format slf::compress slf::scene slf::slf slf::directions slf::core
          PkgConfig::OSGSLF_EPOXY OpenGL::GL)
# The static module libraries bring their whole link interface (MPI, OpenBLAS, GLFW ...); the
# kit keeps only the shared libraries its objects use.
target_link_options(osgSLF PRIVATE -Wl,--as-needed)
if(NOT SLF_FUZZ)  # clang's sanitizer runtimes live in the executable: a shared object leaves them undefined
  target_link_options(osgSLF PRIVATE -Wl,--no-undefined)
endif()
add_library(slf::osg ALIAS osgSLF)

add_subdirectory(${PROJECT_SOURCE_DIR}/plugins/osgdb_slf ${CMAKE_BINARY_DIR}/plugins/osgdb_slf)

# osgslf_render: a package through OSG off-screen to EXR + PNG (tests/osg, scripts/demo.sh).
add_executable(osgslf_render applications/osgslf_render.cpp)
target_link_libraries(osgslf_render PRIVATE osgSLF slf::render)
set_target_properties(osgslf_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
