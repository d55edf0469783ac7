find_package(Threads REQUIRED)
magvis_module(vision SOURCES area_fix.cpp camera.cpp correlator.cpp georef.cpp reference.cpp gdal_imagery.cpp landmarks.cpp fix_estimator.cpp fix_worker.cpp vision_files.cpp
  DEPS magvis::geo magvis::sample magvis::io
  EXTERNAL magvis_opencv Threads::Threads yaml-cpp GDAL::GDAL)
