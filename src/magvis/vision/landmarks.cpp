// Implemented in the next commits.
