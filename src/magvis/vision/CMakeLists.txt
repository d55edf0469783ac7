find_package(Threads REQUIRED)
magvis_module(vision SOURCES camera.cpp georef.cpp reference.cpp landmarks.cpp fix_estimator.cpp fix_worker.cpp
  DEPS magvis::geo magvis::sample
  EXTERNAL magvis_opencv Threads::Threads)
