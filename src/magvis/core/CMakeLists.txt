magvis_module(core SOURCES time.cpp assert.cpp chi_square.cpp format.cpp partial_file.cpp EXTERNAL Eigen3::Eigen)
