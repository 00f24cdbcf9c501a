//! End-to-end tests of `hydrac identify` (filled by its issue).
