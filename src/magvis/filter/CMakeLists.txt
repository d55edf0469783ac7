magvis_module(filter SOURCES magnav_ekf.cpp eskf.cpp measurements.cpp DEPS magvis::ins magvis::mag magvis::sample)
