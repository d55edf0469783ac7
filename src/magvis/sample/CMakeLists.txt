magvis_module(sample DEPS magvis::core)
