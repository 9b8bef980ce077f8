//! Workspace root package: hosts the end-to-end tests in `tests/`.
