slf_add_module(slf
  SOURCES surface_light_field.cpp provenance.cpp exr_io.cpp exr_scan.cpp view_folder.cpp synth.cpp contact_sheet.cpp image_output.cpp
  DEPS slf::directions OpenEXR::OpenEXR nlohmann_json::nlohmann_json)
