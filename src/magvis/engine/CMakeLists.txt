magvis_module(engine SOURCES navigator.cpp
  DEPS magvis::filter magvis::ins magvis::mag magvis::sample)
