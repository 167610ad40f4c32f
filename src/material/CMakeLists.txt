# BTF container and OpenEXR I/O, analytic BRDFs, synthetic BTFs from micro-geometry, UBO2003
# folder import. Uses the slf module for its EXR image reader and pixel-type options.
slf_add_module(material
  SOURCES btf.cpp btf_io.cpp analytic.cpp synthetic.cpp ubo_import.cpp
  DEPS slf::directions slf::slf OpenEXR::OpenEXR)
