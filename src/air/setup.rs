//! (placeholder: filled by the set-up work)
