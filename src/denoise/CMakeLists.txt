# denoise: texture-space denoising of SLFs, neighbourhoods in 3D over the texels' surface points.
slf_add_module(denoise
  SOURCES denoiser.cpp seams.cpp
  DEPS slf::scene slf::slf slf::core)
