//! Python bindings (issue 3).
