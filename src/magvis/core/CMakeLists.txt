magvis_module(core SOURCES time.cpp assert.cpp EXTERNAL Eigen3::Eigen)
