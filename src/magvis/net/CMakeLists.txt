# The LCM message definitions, turned into C++ headers by lcm-gen at build
# time (in the build tree, never committed). Only the codec includes them.
set(lcm_types header_t imu_t scalar_mag_t vector_mag_t baro_t position_fix_t camera_frame_t solution_t)
set(lcm_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/lcm_gen)
set(lcm_defs)
set(lcm_headers)
foreach(t ${lcm_types})
  list(APPEND lcm_defs ${CMAKE_CURRENT_SOURCE_DIR}/lcm/${t}.lcm)
  list(APPEND lcm_headers ${lcm_gen_dir}/magvis_lcm/${t}.hpp)
endforeach()
add_custom_command(
  OUTPUT ${lcm_headers}
  COMMAND ${MAGVIS_LCM_GEN} --cpp --cpp-hpath ${lcm_gen_dir} ${lcm_defs}
  DEPENDS ${lcm_defs}
  COMMENT "lcm-gen: magvis_lcm message types"
  VERBATIM)

magvis_module(net SOURCES codec.cpp sequence.cpp transport.cpp log.cpp latency.cpp pacer.cpp receiver_source.cpp fault_injector.cpp
  ${lcm_headers}
  DEPS magvis::sample
  EXTERNAL PkgConfig::LCM)
# SYSTEM: the generated code is LCM's, not held to our warning flags.
target_include_directories(magvis_net SYSTEM PRIVATE ${lcm_gen_dir})
# LCM 1.3's lcm_coretypes.h encodes and decodes doubles through int64_t
# pointers to the double fields; with strict aliasing the optimiser may drop
# those stores (decoded doubles then read as 0). The codec is the only file
# that includes the generated code. Not with the precompiled header: GCC takes
# the optimisation flags of a precompiled header over the command line's, and
# the shared one is built with strict aliasing.
set_source_files_properties(codec.cpp PROPERTIES COMPILE_OPTIONS -fno-strict-aliasing SKIP_PRECOMPILE_HEADERS ON)
