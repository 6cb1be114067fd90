//! (placeholder: the f64 twin of the transport passes)
