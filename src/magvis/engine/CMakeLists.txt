magvis_module(engine SOURCES navigator.cpp engine.cpp crlb.cpp calibration.cpp
  DEPS magvis::filter magvis::ins magvis::mag magvis::sample)
