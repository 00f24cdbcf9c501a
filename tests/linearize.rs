//! End-to-end tests of `hydrac linearize` (filled by its issue).
