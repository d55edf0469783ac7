magvis_module(vision SOURCES camera.cpp georef.cpp reference.cpp landmarks.cpp fix_estimator.cpp
  DEPS magvis::geo magvis::sample
  EXTERNAL magvis_opencv)
