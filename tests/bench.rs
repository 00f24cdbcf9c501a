//! End-to-end tests of `hydrac bench` (filled by its issue).
