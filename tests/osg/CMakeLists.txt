if(NOT TARGET osgSLF)
  return()
endif()
# The kit against slf render (same package, same camera, off-screen under Xvfb: OSG's pbuffer is
# GLX), the plugin through osgDB, and bad input through the plugin.
slf_add_test(osg SOURCES test_osg.cpp DEPS osgSLF Eigen3::Eigen fmt::fmt Imath::Imath OpenEXR::OpenEXR LABELS gl)
target_compile_definitions(test_osg PRIVATE OSGSLF_RENDER="$<TARGET_FILE:osgslf_render>"
                                            OSGSLF_LIBRARY_DIR="${CMAKE_BINARY_DIR}/lib")
add_dependencies(test_osg slf osgslf_render osgdb_slfscene osgdb_slfc)
