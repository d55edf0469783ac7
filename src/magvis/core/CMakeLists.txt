magvis_module(core SOURCES time.cpp assert.cpp chi_square.cpp format.cpp EXTERNAL Eigen3::Eigen)
