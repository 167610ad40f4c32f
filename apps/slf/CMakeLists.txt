add_executable(slf main.cpp cmd_info.cpp cmd_import.cpp cmd_export.cpp cmd_resample.cpp cmd_slices.cpp cmd_synth.cpp)
target_link_libraries(slf PRIVATE slf::slf CLI11::CLI11)
set_target_properties(slf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
