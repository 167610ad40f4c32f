# The osgDB ReaderWriter of osgSLF, one module per extension osgDB looks up (osgdb_<ext>.so in
# <build>/lib/osgPlugins-<OSG version>/): osgdb_slfscene for packages, osgdb_slfc for a single
# compressed SLF. Both are the same small source over libosgSLF.
set(SLF_OSG_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/osgPlugins-${OPENSCENEGRAPH_VERSION} CACHE INTERNAL "")
foreach(ext slfscene slfc)
  add_library(osgdb_${ext} MODULE ReaderWriterSLF.cpp)
  target_compile_definitions(osgdb_${ext} PRIVATE SLF_PLUGIN_NAME=${ext})
  target_link_libraries(osgdb_${ext} PRIVATE osgSLF)
  set_target_properties(osgdb_${ext} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${SLF_OSG_PLUGIN_DIR})
endforeach()
