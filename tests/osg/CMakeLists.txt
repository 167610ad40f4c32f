if(NOT TARGET osgSLF)
  return()
endif()
# The kit against slf render (same package, same camera, off-screen under Xvfb: OSG's pbuffer is
# GLX), the plugin through osgDB, and bad input through the plugin.
# osgGA: the test computes stock osgviewer's home view with its TrackballManipulator.
find_package(OpenSceneGraph 3.6 QUIET COMPONENTS osgGA)
slf_add_test(osg SOURCES test_osg.cpp DEPS osgSLF Eigen3::Eigen fmt::fmt Imath::Imath OpenEXR::OpenEXR ${OSGGA_LIBRARY} LABELS gl)
# Stock OSG tools (osgconv) are not instrumented: in a sanitized build they can load the
# instrumented plugins only with the ASan runtime preloaded (it must come first).
set(OSGSLF_TOOL_PRELOAD "")
if(SLF_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_runtime
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(OSGSLF_TOOL_PRELOAD "LD_PRELOAD=${asan_runtime} ")
endif()
target_compile_definitions(test_osg PRIVATE OSGSLF_RENDER="$<TARGET_FILE:osgslf_render>"
                                            OSGSLF_LIBRARY_DIR="${CMAKE_BINARY_DIR}/lib"
                                            OSGSLF_TOOL_PRELOAD="${OSGSLF_TOOL_PRELOAD}")
add_dependencies(test_osg slf osgslf_render osgdb_slfscene osgdb_slfc)
