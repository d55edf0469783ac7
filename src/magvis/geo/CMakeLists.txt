magvis_module(geo SOURCES wgs84.cpp attitude.cpp
  DEPS magvis::core magvis::sample
  EXTERNAL ${GeographicLib_LIBRARIES})
target_include_directories(magvis_geo SYSTEM PUBLIC ${GeographicLib_INCLUDE_DIRS})
