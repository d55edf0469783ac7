magvis_module(mag SOURCES main_field.cpp DEPS magvis::geo)
