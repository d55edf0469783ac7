magvis_module(mag SOURCES main_field.cpp map.cpp DEPS magvis::geo)
