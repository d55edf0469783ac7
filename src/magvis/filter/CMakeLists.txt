magvis_module(filter SOURCES magnav_ekf.cpp eskf.cpp measurements.cpp mpf.cpp DEPS magvis::ins magvis::mag magvis::sample)
