magvis_module(mag SOURCES main_field.cpp map.cpp continuation.cpp map_error.cpp map_stack.cpp synthetic_map.cpp butterworth.cpp gridding.cpp
  tolles_lawson.cpp
  DEPS magvis::geo
  EXTERNAL ${MAGVIS_FFTW3_THREADS_LIBRARY} PkgConfig::FFTW3)
# The magnetic models shipped in the source tree (data/magnetic), found by
# MainField::load when no folder is given (and ../share/magvis/magnetic beside
# an installed binary before it).
set_property(SOURCE main_field.cpp APPEND PROPERTY COMPILE_DEFINITIONS MAGVIS_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
