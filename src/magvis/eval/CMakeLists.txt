magvis_module(eval SOURCES metrics.cpp DEPS magvis::core)
